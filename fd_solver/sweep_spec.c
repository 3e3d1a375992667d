/* The sweep spec (docs/sweep.md): its JSON, checked key by key against what it may hold, its
 * axes expanded (each_tissue makes one value per tissue) and its cases named. */
#include "vp_sweep.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_montage_json.h"
#include "vp_units.h"

/* A key of obj that is not in allowed (NULL-terminated) is an error: a typo must not pass. */
static vp_status known_keys(const cJSON *obj, const char *what, const char *const *allowed)
{
    const cJSON *it;
    cJSON_ArrayForEach(it, obj)
    {
        int ok = 0;
        for (int i = 0; allowed[i] && !ok; i++) ok = it->string && strcmp(it->string, allowed[i]) == 0;
        if (!ok) return vp_error_set(VP_ERR_FORMAT, "%s: unknown key \"%s\"", what, it->string ? it->string : "?");
    }
    return VP_OK;
}

static vp_status quantity(const cJSON *it, const char *unit, const char *what, double *out)
{
    if (cJSON_IsNumber(it)) *out = it->valuedouble;
    else if (!cJSON_IsString(it) || vp_parse_quantity(it->valuestring, unit, what, out))
        return vp_error_set(VP_ERR_FORMAT, "%s: expected a number (%s)", what, unit);
    if (!isfinite(*out)) return vp_error_set(VP_ERR_FORMAT, "%s: not a finite number", what);
    return VP_OK;
}

static vp_status name_of(const cJSON *o, const char *what, char *name, const char *fallback)
{
    const cJSON *n = cJSON_GetObjectItemCaseSensitive(o, "name");
    if (!n) {
        if (!fallback) return vp_error_set(VP_ERR_FORMAT, "%s: \"name\" is missing", what);
        snprintf(name, VP_NAME_MAX, "%s", fallback);
        return VP_OK;
    }
    if (!cJSON_IsString(n) || !n->valuestring[0] || strlen(n->valuestring) >= VP_NAME_MAX || strchr(n->valuestring, '/'))
        return vp_error_set(VP_ERR_FORMAT, "%s: \"name\" must be a string of 1..%d characters without '/'", what,
                            VP_NAME_MAX - 1);
    snprintf(name, VP_NAME_MAX, "%s", n->valuestring);
    return VP_OK;
}

static vp_status read_montage(const cJSON *o, const vp_sweep_spec *spec, const char *what, vp_sweep_montage *m)
{
    static const char *const keys[] = {"name", "anode", "cathode", "current", "pad", "electrodes", "bc", "file", NULL};
    vp_status st = known_keys(o, what, keys);
    if (st) return st;
    vp_solve_config_default(&m->el);
    m->el.bc = spec->base.bc;
    vp_pad_spec pad = spec->pad;
    const cJSON *p = cJSON_GetObjectItemCaseSensitive(o, "pad");
    if (p && (st = vp_pad_from_json(p, what, &pad))) return st;
    const cJSON *an = cJSON_GetObjectItemCaseSensitive(o, "anode"), *ca = cJSON_GetObjectItemCaseSensitive(o, "cathode");
    const cJSON *els = cJSON_GetObjectItemCaseSensitive(o, "electrodes"), *file = cJSON_GetObjectItemCaseSensitive(o, "file");
    int forms = (an || ca) + !!els + !!file;
    if (forms != 1)
        return vp_error_set(VP_ERR_FORMAT, "%s: give either \"anode\" and \"cathode\", \"electrodes\" or \"file\"", what);
    char fallback[VP_NAME_MAX] = "";
    if (an || ca) {
        if (!cJSON_IsString(an) || !cJSON_IsString(ca))
            return vp_error_set(VP_ERR_FORMAT, "%s: \"anode\" and \"cathode\" must both be positions", what);
        double I = spec->current_A;
        const cJSON *cur = cJSON_GetObjectItemCaseSensitive(o, "current");
        if (cur && (st = quantity(cur, "A", what, &I))) return st;
        if (!(I > 0)) return vp_error_set(VP_ERR_FORMAT, "%s: the current must be > 0", what);
        m->el.el = calloc(2, sizeof *m->el.el);
        if (!m->el.el) return vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
        m->el.n_el = 2;
        for (int e = 0; e < 2; e++) {
            vp_electrode_spec_default(&m->el.el[e]);
            m->el.el[e].pad = pad;
            snprintf(m->el.el[e].name, VP_NAME_MAX, "%s", e ? "cathode" : "anode");
            snprintf(m->el.el[e].position, sizeof m->el.el[e].position, "%s", e ? ca->valuestring : an->valuestring);
            m->el.el[e].current_A = e ? -I : I;
        }
        snprintf(fallback, sizeof fallback, "%.30s-%.30s", an->valuestring, ca->valuestring);
    } else {
        m->el.bc_given = spec->base.bc_given;
        if (els) st = vp_montage_from_json(o, what, &pad, &m->el);
        else if (!cJSON_IsString(file)) st = vp_error_set(VP_ERR_FORMAT, "%s: \"file\" must be a path", what);
        else st = vp_montage_read(file->valuestring, &pad, &m->el);
        if (st) return st;
        if (m->el.bc != spec->base.bc)
            return vp_error_set(VP_ERR_FORMAT, "%s: the montage's \"bc\" differs from the spec's \"bc\"", what);
    }
    if ((st = vp_montage_check(&m->el))) return vp_error_set(st, "%s: %s", what, vp_error_message());
    return name_of(o, what, m->name, fallback[0] ? fallback : NULL);
}

static vp_status add_set(vp_sweep_sigma *s, const char *what, const char *tissue, int factor, double value)
{
    if (s->n_set == VP_SWEEP_MAX_SET) return vp_error_set(VP_ERR_FORMAT, "%s: more than %d conductivities", what, VP_SWEEP_MAX_SET);
    if (!isfinite(value) || value < 0 || (factor && value == 0))
        return vp_error_set(VP_ERR_FORMAT, "%s: %s %s %g is not a conductivity", what, tissue, factor ? "factor" : "S/m", value);
    vp_sweep_set *q = &s->set[s->n_set++];
    snprintf(q->tissue, sizeof q->tissue, "%s", tissue);
    q->factor = factor, q->value = value;
    return VP_OK;
}

static vp_status check_tissue(const vp_tissue_table *t, const char *what, const char *name)
{
    if (t && !vp_tissue_table_find_name(t, name))
        return vp_error_set(VP_ERR_FORMAT, "%s: the volume has no tissue '%s'", what, name);
    return VP_OK;
}

/* "+20%", "-20%", "+-20%" (both) into factors */
static vp_status parse_steps(const char *s, const char *what, double f[2], int *n)
{
    int both = strncmp(s, "+-", 2) == 0 || strncmp(s, "\u00b1", 2) == 0;
    const char *num = both ? s + 2 : s;
    char *end;
    double pct = strtod(num, &end);
    if (end == num || strcmp(end, "%") != 0 || !(fabs(pct) > 0) || !(fabs(pct) < 100))
        return vp_error_set(VP_ERR_FORMAT, "%s: \"each_tissue\" must be like \"+20%%\", \"-10%%\" or \"+-20%%\", not \"%s\"", what, s);
    if (both) f[0] = 1 + fabs(pct) / 100, f[1] = 1 - fabs(pct) / 100, *n = 2;
    else f[0] = 1 + pct / 100, *n = 1;
    return VP_OK;
}

/* One entry of a conductivities axis: appends one value, or one per tissue (each_tissue). */
static vp_status read_sigma(const cJSON *o, const vp_tissue_table *t, const char *what, vp_sweep_axis *ax)
{
    static const char *const keys[] = {"name", "set", "factor", "each_tissue", "tissues", "homogeneous", NULL};
    vp_status st = known_keys(o, what, keys);
    if (st) return st;
    const cJSON *each = cJSON_GetObjectItemCaseSensitive(o, "each_tissue");
    if (each) {
        double f[2];
        int nf = 0;
        if (!cJSON_IsString(each) || (st = parse_steps(each->valuestring, what, f, &nf))) return st ? st : vp_error_set(VP_ERR_FORMAT, "%s: \"each_tissue\" must be a string", what);
        const cJSON *list = cJSON_GetObjectItemCaseSensitive(o, "tissues");
        int n = list && cJSON_IsArray(list) ? cJSON_GetArraySize(list) : (t ? t->n : 0);
        if (list && !cJSON_IsArray(list) && !(cJSON_IsString(list) && strcmp(list->valuestring, "all") == 0))
            return vp_error_set(VP_ERR_FORMAT, "%s: \"tissues\" must be a list of names or \"all\"", what);
        if (!list || !cJSON_IsArray(list)) list = NULL;
        if (n == 0) return vp_error_set(VP_ERR_FORMAT, "%s: \"each_tissue\" has no tissue to vary", what);
        vp_sweep_sigma *grown = realloc(ax->sigma, ((size_t)ax->n + (size_t)n * nf) * sizeof *grown);
        if (!grown) return vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
        ax->sigma = grown;
        for (int i = 0; i < n; i++) {
            const char *tn;
            if (list) {
                const cJSON *x = cJSON_GetArrayItem(list, i);
                if (!cJSON_IsString(x)) return vp_error_set(VP_ERR_FORMAT, "%s: \"tissues\" must be names", what);
                tn = x->valuestring;
            } else {
                tn = t->rows[i].name;
                if (!(t->rows[i].sigma > 0)) continue; /* a non-conducting tissue has nothing to vary */
            }
            if ((st = check_tissue(t, what, tn))) return st;
            for (int q = 0; q < nf; q++) {
                vp_sweep_sigma *s = &ax->sigma[ax->n++];
                memset(s, 0, sizeof *s);
                snprintf(s->name, sizeof s->name, "%.40s%+.0f%%", tn, 100 * (f[q] - 1));
                if ((st = add_set(s, what, tn, 1, f[q]))) return st;
            }
        }
        return VP_OK;
    }
    vp_sweep_sigma *grown = realloc(ax->sigma, ((size_t)ax->n + 1) * sizeof *grown);
    if (!grown) return vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
    ax->sigma = grown;
    vp_sweep_sigma *s = &ax->sigma[ax->n];
    memset(s, 0, sizeof *s);
    if ((st = name_of(o, what, s->name, NULL))) return st;
    for (int factor = 0; factor < 2; factor++) {
        const cJSON *set = cJSON_GetObjectItemCaseSensitive(o, factor ? "factor" : "set"), *it;
        if (!set) continue;
        if (!cJSON_IsObject(set))
            return vp_error_set(VP_ERR_FORMAT, "%s: \"%s\" must map tissue names to numbers", what, factor ? "factor" : "set");
        cJSON_ArrayForEach(it, set)
        {
            if (!cJSON_IsNumber(it)) return vp_error_set(VP_ERR_FORMAT, "%s: %s must be a number", what, it->string);
            if ((st = check_tissue(t, what, it->string)) || (st = add_set(s, what, it->string, factor, it->valuedouble)))
                return st;
        }
    }
    const cJSON *hom = cJSON_GetObjectItemCaseSensitive(o, "homogeneous");
    if (hom) {
        if (!cJSON_IsArray(hom) || cJSON_GetArraySize(hom) < 2 || cJSON_GetArraySize(hom) > 16)
            return vp_error_set(VP_ERR_FORMAT, "%s: \"homogeneous\" must list 2 to 16 tissues", what);
        const cJSON *it;
        cJSON_ArrayForEach(it, hom)
        {
            if (!cJSON_IsString(it) || (st = check_tissue(t, what, it->valuestring)))
                return st ? st : vp_error_set(VP_ERR_FORMAT, "%s: \"homogeneous\" must list tissue names", what);
            snprintf(s->homog[s->n_homog++], VP_NAME_MAX, "%s", it->valuestring);
        }
    }
    ax->n++;
    return VP_OK;
}

static vp_status read_axis(const cJSON *o, const vp_sweep_spec *spec, const vp_tissue_table *t, int index, vp_sweep_axis *ax)
{
    char what[4400];
    snprintf(what, sizeof what, "%s: axis %d", spec->path, index + 1);
    static const char *const keys[] = {"name", "montages", "conductivities", "scale", "resolution_mm", NULL};
    vp_status st = known_keys(o, what, keys);
    if (st) return st;
    const char *kinds[4] = {"montages", "conductivities", "scale", "resolution_mm"};
    int which = -1, count = 0;
    for (int k = 0; k < 4; k++)
        if (cJSON_GetObjectItemCaseSensitive(o, kinds[k])) which = k, count++;
    if (count != 1)
        return vp_error_set(VP_ERR_FORMAT, "%s: an axis holds exactly one of \"montages\", \"conductivities\", \"scale\" or "
                                           "\"resolution_mm\"", what);
    ax->kind = (vp_axis_kind)which;
    static const char *const default_names[4] = {"montage", "sigma", "scale", "resolution"};
    if ((st = name_of(o, what, ax->name, default_names[which]))) return st;
    const cJSON *arr = cJSON_GetObjectItemCaseSensitive(o, kinds[which]);
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) == 0)
        return vp_error_set(VP_ERR_FORMAT, "%s: \"%s\" must be a non-empty list", what, kinds[which]);
    const int n = cJSON_GetArraySize(arr);
    if (which == VP_AXIS_MONTAGE && !(ax->montage = calloc((size_t)n, sizeof *ax->montage)))
        return vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
    if (which >= VP_AXIS_SCALE && !(ax->num = calloc((size_t)n, sizeof *ax->num)))
        return vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
    const cJSON *it;
    int i = 0;
    cJSON_ArrayForEach(it, arr)
    {
        char w[4500];
        snprintf(w, sizeof w, "%s, value %d", what, i + 1);
        if (which == VP_AXIS_MONTAGE) {
            if (!cJSON_IsObject(it)) return vp_error_set(VP_ERR_FORMAT, "%s: a montage must be an object", w);
            if ((st = read_montage(it, spec, w, &ax->montage[ax->n++]))) return st;
        } else if (which == VP_AXIS_SIGMA) {
            if (!cJSON_IsObject(it)) return vp_error_set(VP_ERR_FORMAT, "%s: a conductivity set must be an object", w);
            if ((st = read_sigma(it, t, w, ax))) return st;
        } else {
            double lo = which == VP_AXIS_SCALE ? 0.5 : 0.05, hi = which == VP_AXIS_SCALE ? 2.0 : 50;
            if (!cJSON_IsNumber(it) || !(it->valuedouble >= lo && it->valuedouble <= hi))
                return vp_error_set(VP_ERR_FORMAT, "%s: expected a number in %g..%g", w, lo, hi);
            ax->num[ax->n++] = it->valuedouble;
        }
        i++;
    }
    return VP_OK;
}

/* the name of value v of axis a in case names */
static void value_name(const vp_sweep_axis *a, int v, char *out, size_t cap)
{
    if (a->kind == VP_AXIS_MONTAGE) snprintf(out, cap, "%s", a->montage[v].name);
    else if (a->kind == VP_AXIS_SIGMA) snprintf(out, cap, "%s", a->sigma[v].name);
    else if (a->kind == VP_AXIS_SCALE) snprintf(out, cap, "x%g", a->num[v]);
    else snprintf(out, cap, "%gmm", a->num[v]);
}

void vp_sweep_case(const vp_sweep_spec *spec, size_t q, int idx[VP_SWEEP_MAX_AXES], char name[256])
{
    size_t r = q;
    for (int a = spec->n_axis - 1; a >= 0; a--) {
        idx[a] = (int)(r % (size_t)spec->axis[a].n);
        r /= (size_t)spec->axis[a].n;
    }
    size_t len = 0;
    name[0] = '\0';
    for (int a = 0; a < spec->n_axis; a++) {
        char v[VP_NAME_MAX + 16];
        value_name(&spec->axis[a], idx[a], v, sizeof v);
        len += (size_t)snprintf(name + len, len < 256 ? 256 - len : 0, "%s%s", a ? "/" : "", v);
    }
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

vp_status vp_sweep_spec_read(const char *path, const vp_tissue_table *tissues, vp_sweep_spec *spec)
{
    memset(spec, 0, sizeof *spec);
    snprintf(spec->path, sizeof spec->path, "%s", path);
    vp_solve_config_default(&spec->base);
    vp_electrode_spec d;
    vp_electrode_spec_default(&d);
    spec->pad = d.pad;
    spec->current_A = 0.002;
    spec->field_bits = VP_OUT_DEFAULT;
    spec->png = 1;
    char *txt;
    vp_status st = vp_json_file_text(path, "sweep spec", &txt);
    if (st) return st;
    cJSON *root = cJSON_Parse(txt);
    free(txt);
    if (!root || !cJSON_IsObject(root)) {
        cJSON_Delete(root);
        return vp_error_set(VP_ERR_FORMAT, "%s: not a JSON object", path);
    }
    static const char *const keys[] = {"current", "bc", "superposition", "pad", "pad_sigma", "faces", "tol", "max_iter",
                                       "axes", "fields", "field_list", "png", "measure_cold", "comment", NULL};
    const cJSON *it;
    if ((st = known_keys(root, path, keys))) goto done;
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "current")) && (st = quantity(it, "A", path, &spec->current_A))) goto done;
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "bc"))) {
        if (cJSON_IsString(it) && strcmp(it->valuestring, "voltage") == 0) spec->base.bc = VP_BC_VOLTAGE;
        else if (cJSON_IsString(it) && strcmp(it->valuestring, "current") == 0) spec->base.bc = VP_BC_CURRENT;
        else {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"bc\" must be \"voltage\" or \"current\"", path);
            goto done;
        }
        spec->base.bc_given = 1;
    }
    spec->superposition = spec->base.bc == VP_BC_CURRENT;
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "superposition"))) {
        if (!cJSON_IsBool(it) || (cJSON_IsTrue(it) && spec->base.bc != VP_BC_CURRENT)) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"superposition\" is true or false, and true needs \"bc\": \"current\"", path);
            goto done;
        }
        spec->superposition = cJSON_IsTrue(it);
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "pad")) && (st = vp_pad_from_json(it, path, &spec->pad))) goto done;
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "pad_sigma"))) {
        if (!cJSON_IsNumber(it) || !(it->valuedouble > 0)) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"pad_sigma\" must be a conductivity > 0 S/m", path);
            goto done;
        }
        spec->base.pad_sigma = it->valuedouble;
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "faces"))) {
        if (cJSON_IsString(it) && strcmp(it->valuestring, "subvoxel") == 0) spec->base.faces = VP_FACES_SUBVOXEL;
        else if (cJSON_IsString(it) && strcmp(it->valuestring, "harmonic") == 0) spec->base.faces = VP_FACES_HARMONIC;
        else {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"faces\" must be \"subvoxel\" or \"harmonic\"", path);
            goto done;
        }
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "tol"))) {
        if (!cJSON_IsNumber(it) || !(it->valuedouble > 0 && it->valuedouble < 1)) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"tol\" must be in (0, 1)", path);
            goto done;
        }
        spec->base.solve.tol = it->valuedouble;
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "max_iter"))) {
        if (!cJSON_IsNumber(it) || it->valuedouble < 1) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"max_iter\" must be >= 1", path);
            goto done;
        }
        spec->base.solve.max_iter = (int)it->valuedouble;
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "png"))) spec->png = cJSON_IsTrue(it);
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "measure_cold"))) spec->measure_cold = cJSON_IsTrue(it);
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "field_list"))) {
        if (!cJSON_IsString(it) || (st = vp_solve_fields_parse(it->valuestring, &spec->field_bits))) {
            if (!st) st = vp_error_set(VP_ERR_FORMAT, "%s: \"field_list\" must be like \"magE,phi\"", path);
            goto done;
        }
    }
    const cJSON *axes = cJSON_GetObjectItemCaseSensitive(root, "axes");
    if (!cJSON_IsArray(axes) || cJSON_GetArraySize(axes) == 0 || cJSON_GetArraySize(axes) > VP_SWEEP_MAX_AXES) {
        st = vp_error_set(VP_ERR_FORMAT, "%s: \"axes\" must list 1 to %d axes", path, VP_SWEEP_MAX_AXES);
        goto done;
    }
    int nmont = 0, nres = 0, nscale = 0;
    cJSON_ArrayForEach(it, axes)
    {
        vp_sweep_axis *ax = &spec->axis[spec->n_axis];
        if (!cJSON_IsObject(it)) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: axis %d is not an object", path, spec->n_axis + 1);
            goto done;
        }
        st = read_axis(it, spec, tissues, spec->n_axis, ax);
        spec->n_axis++;
        if (st) goto done;
        nmont += ax->kind == VP_AXIS_MONTAGE, nres += ax->kind == VP_AXIS_RES, nscale += ax->kind == VP_AXIS_SCALE;
    }
    if (nmont != 1 || nres > 1 || nscale > 1) {
        st = vp_error_set(VP_ERR_FORMAT, "%s: a spec has exactly one montage axis and at most one scale and one resolution "
                                         "axis", path);
        goto done;
    }
    for (int a = 0; a < spec->n_axis; a++)
        for (int b = 0; b < a; b++)
            if (strcmp(spec->axis[a].name, spec->axis[b].name) == 0) {
                st = vp_error_set(VP_ERR_FORMAT, "%s: two axes named \"%s\"", path, spec->axis[a].name);
                goto done;
            }
    spec->n_cases = 1;
    for (int a = 0; a < spec->n_axis; a++) spec->n_cases *= (size_t)spec->axis[a].n;
    if (spec->n_cases == 0 || spec->n_cases > 1000000) {
        st = vp_error_set(VP_ERR_FORMAT, "%s: the axes make %zu cases", path, spec->n_cases);
        goto done;
    }
    /* duplicate case names: two values of one axis with one name */
    {
        char **names = malloc(spec->n_cases * sizeof *names);
        char *buf = malloc(spec->n_cases * 256);
        if (!names || !buf) {
            free(names), free(buf);
            st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
            goto done;
        }
        int idx[VP_SWEEP_MAX_AXES];
        for (size_t q = 0; q < spec->n_cases; q++) {
            names[q] = buf + 256 * q;
            vp_sweep_case(spec, q, idx, names[q]);
        }
        qsort(names, spec->n_cases, sizeof *names, cmp_str);
        for (size_t q = 1; q < spec->n_cases && !st; q++)
            if (strcmp(names[q], names[q - 1]) == 0)
                st = vp_error_set(VP_ERR_FORMAT, "%s: two cases are named \"%s\" (give the values distinct names)", path,
                                  names[q]);
        free(names), free(buf);
        if (st) goto done;
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(root, "fields"))) {
        if (cJSON_IsString(it) && strcmp(it->valuestring, "none") == 0) {
        } else if (cJSON_IsObject(it) && cJSON_IsNumber(cJSON_GetObjectItemCaseSensitive(it, "max"))) {
            spec->fields_max = (int)cJSON_GetObjectItemCaseSensitive(it, "max")->valuedouble;
        } else if (cJSON_IsArray(it)) {
            spec->n_fields = cJSON_GetArraySize(it);
            spec->fields = calloc((size_t)spec->n_fields + 1, sizeof *spec->fields);
            if (!spec->fields) {
                st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
                goto done;
            }
            int i = 0, idx[VP_SWEEP_MAX_AXES];
            const cJSON *f;
            cJSON_ArrayForEach(f, it)
            {
                if (!cJSON_IsString(f)) {
                    st = vp_error_set(VP_ERR_FORMAT, "%s: \"fields\" must list case names", path);
                    goto done;
                }
                int found = 0;
                char nm[256];
                for (size_t q = 0; q < spec->n_cases && !found; q++) vp_sweep_case(spec, q, idx, nm), found = strcmp(nm, f->valuestring) == 0;
                if (!found) {
                    st = vp_error_set(VP_ERR_FORMAT, "%s: \"fields\" names the case \"%s\", which the axes do not make", path,
                                      f->valuestring);
                    goto done;
                }
                snprintf(spec->fields[i++], 256, "%s", f->valuestring);
            }
        } else {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"fields\" is a list of case names, {\"max\": N} or \"none\"", path);
            goto done;
        }
    }
done:
    cJSON_Delete(root);
    if (st) vp_sweep_spec_free(spec);
    return st;
}

void vp_sweep_spec_free(vp_sweep_spec *spec)
{
    for (int a = 0; a < spec->n_axis; a++) {
        vp_sweep_axis *ax = &spec->axis[a];
        for (int v = 0; ax->montage && v < ax->n; v++) vp_solve_config_free(&ax->montage[v].el);
        free(ax->montage), free(ax->sigma), free(ax->num);
    }
    free(spec->fields);
    memset(spec, 0, sizeof *spec);
}
