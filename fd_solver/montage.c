/* Montages: electrode specifications from the command line or a montage JSON file, pad sizes,
 * per-run conductivity overrides, and the check that the currents are sane and sum to zero. */
#include "vp_solve.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "vp_montage_json.h"
#include "vp_units.h"


void vp_electrode_spec_default(vp_electrode_spec *e)
{
    memset(e, 0, sizeof *e);
    e->pad.shape = VP_PAD_RECT;
    e->pad.size_mm[0] = e->pad.size_mm[1] = 50;
    e->pad.thickness_mm = 3;
    e->pad.angle_deg = 0;
}

void vp_solve_config_default(vp_solve_config *c)
{
    memset(c, 0, sizeof *c);
    c->bc = VP_BC_VOLTAGE;
    c->pad_sigma = -1;
    c->faces = VP_FACES_DEFAULT;
    vp_fd_solve_opts_default(&c->solve);
}

void vp_solve_config_free(vp_solve_config *c)
{
    free(c->el);
    c->el = NULL, c->n_el = 0;
}

/* a positive decimal number of mm filling [s, e) (strtod alone would also take hexadecimal,
 * "0x50" as 80, and "inf") */
static int mm_number(const char *s, const char *e, double *v)
{
    if (e == s || (size_t)(e - s) >= 64 || strspn(s, "0123456789.eE+-") < (size_t)(e - s)) return 0;
    char buf[64], *end;
    memcpy(buf, s, (size_t)(e - s));
    buf[e - s] = '\0';
    *v = strtod(buf, &end);
    return *end == '\0' && isfinite(*v) && *v > 0;
}

vp_status vp_pad_size_parse(const char *s, vp_pad_spec *spec)
{
    double v[2];
    const char *x = strpbrk(s, "xX"), *e = s + strlen(s);
    if (!mm_number(s, x ? x : e, &v[0]) || (x && !mm_number(x + 1, e, &v[1]))) goto bad;
    if (!x) v[1] = v[0];
    spec->size_mm[0] = v[0], spec->size_mm[1] = v[1];
    return VP_OK;
bad:
    return vp_error_set(VP_ERR_ARG, "pad size '%s': expected WxH in mm (e.g. 50x50) or a disc diameter (e.g. 10)", s);
}

vp_status vp_sigma_overrides_apply(vp_tissue_table *t, const char *spec)
{
    char buf[2048];
    if (strlen(spec) >= sizeof buf) return vp_error_set(VP_ERR_ARG, "--sigma: the list is too long");
    strcpy(buf, spec);
    char *save = NULL;
    int n = 0;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save), n++) {
        char *eq = strchr(tok, '=');
        if (!eq) return vp_error_set(VP_ERR_ARG, "--sigma: '%s' should be TISSUE=S_per_m", tok);
        *eq = '\0';
        char *end;
        errno = 0;
        double s = strtod(eq + 1, &end);
        if (end == eq + 1 || *end || errno) return vp_error_set(VP_ERR_ARG, "--sigma: '%s' is not a number", eq + 1);
        if (!isfinite(s) || s < 0)
            return vp_error_set(VP_ERR_ARG, "--sigma: conductivity of %s must be finite and >= 0 S/m, not %s", tok, eq + 1);
        const vp_tissue *row = vp_tissue_table_find_name(t, tok);
        if (!row) return vp_error_set(VP_ERR_ARG, "--sigma: the volume has no tissue '%s'", tok);
        vp_tissue_table_find_id_mut(t, row->id)->sigma = s;
    }
    if (n == 0) return vp_error_set(VP_ERR_ARG, "--sigma: empty list");
    return VP_OK;
}

static vp_status json_number_or_quantity(const cJSON *it, const char *unit, const char *what, double *out)
{
    if (cJSON_IsNumber(it)) {
        *out = it->valuedouble;
        return VP_OK;
    }
    if (cJSON_IsString(it)) return vp_parse_quantity(it->valuestring, unit, what, out); /* "2mA", "-500uA" */
    return vp_error_set(VP_ERR_FORMAT, "%s: expected a number", what);
}

vp_status vp_json_file_text(const char *path, const char *what_kind, char **out)
{
    *out = NULL;
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    if (len < 0 || len > (1 << 24)) {
        fclose(fp);
        return vp_error_set(VP_ERR_FORMAT, "%s: not a %s file", path, what_kind);
    }
    char *txt = malloc((size_t)len + 1);
    if (!txt || fread(txt, 1, (size_t)len, fp) != (size_t)len) {
        free(txt), fclose(fp);
        return vp_error_set(VP_ERR_IO, "%s: cannot read", path);
    }
    fclose(fp);
    txt[len] = '\0';
    *out = txt;
    return VP_OK;
}

vp_status vp_pad_from_json(const cJSON *e, const char *what, vp_pad_spec *pad)
{
    const cJSON *it;
    if ((it = cJSON_GetObjectItemCaseSensitive(e, "shape"))) {
        if (cJSON_IsString(it) && strcmp(it->valuestring, "rect") == 0) pad->shape = VP_PAD_RECT;
        else if (cJSON_IsString(it) && strcmp(it->valuestring, "disc") == 0) pad->shape = VP_PAD_DISC;
        else return vp_error_set(VP_ERR_FORMAT, "%s: \"shape\" must be \"rect\" or \"disc\"", what);
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(e, "size"))) {
        if (cJSON_IsNumber(it) && it->valuedouble > 0) pad->size_mm[0] = pad->size_mm[1] = it->valuedouble;
        else if (!cJSON_IsString(it) || vp_pad_size_parse(it->valuestring, pad))
            return vp_error_set(VP_ERR_FORMAT, "%s: \"size\" must be \"WxH\" or a diameter in mm", what);
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(e, "thickness"))) {
        if (!cJSON_IsNumber(it) || !(it->valuedouble >= 0))
            return vp_error_set(VP_ERR_FORMAT, "%s: \"thickness\" must be a number of mm >= 0", what);
        pad->thickness_mm = it->valuedouble;
    }
    if ((it = cJSON_GetObjectItemCaseSensitive(e, "angle"))) {
        if (!cJSON_IsNumber(it)) return vp_error_set(VP_ERR_FORMAT, "%s: \"angle\" must be a number of degrees", what);
        pad->angle_deg = it->valuedouble;
    }
    return VP_OK;
}

vp_status vp_montage_read(const char *path, const vp_pad_spec *pad_default, vp_solve_config *c)
{
    char *txt;
    vp_status st = vp_json_file_text(path, "montage", &txt);
    if (st) return st;
    cJSON *root = cJSON_Parse(txt);
    free(txt);
    if (!root) return vp_error_set(VP_ERR_FORMAT, "%s: invalid JSON", path);
    st = vp_montage_from_json(root, path, pad_default, c);
    cJSON_Delete(root);
    return st;
}

vp_status vp_montage_from_json(const cJSON *root, const char *path, const vp_pad_spec *pad_default, vp_solve_config *c)
{
    vp_status st = VP_OK;
    char what[4200];
    const cJSON *bc = cJSON_GetObjectItemCaseSensitive(root, "bc");
    if (bc) {
        vp_bc_kind k;
        if (cJSON_IsString(bc) && strcmp(bc->valuestring, "voltage") == 0) k = VP_BC_VOLTAGE;
        else if (cJSON_IsString(bc) && strcmp(bc->valuestring, "current") == 0) k = VP_BC_CURRENT;
        else {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"bc\" must be \"voltage\" or \"current\"", path);
            goto done;
        }
        if (c->bc_given && k != c->bc) {
            st = vp_error_set(VP_ERR_ARG, "%s: \"bc\": \"%s\" disagrees with --bc %s (give one of them)", path,
                              bc->valuestring, c->bc == VP_BC_VOLTAGE ? "voltage" : "current");
            goto done;
        }
        c->bc = k;
    }
    const cJSON *els = cJSON_GetObjectItemCaseSensitive(root, "electrodes");
    int n = cJSON_GetArraySize(els);
    if (!cJSON_IsArray(els) || n < 2) {
        st = vp_error_set(VP_ERR_FORMAT, "%s: \"electrodes\" must be an array of at least two electrodes", path);
        goto done;
    }
    vp_electrode_spec *arr = realloc(c->el, sizeof *arr * (size_t)(c->n_el + n));
    if (!arr) {
        st = vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
        goto done;
    }
    c->el = arr;
    int i = 0;
    const cJSON *e;
    cJSON_ArrayForEach(e, els)
    {
        vp_electrode_spec *s = &c->el[c->n_el];
        vp_electrode_spec_default(s);
        s->pad = *pad_default;
        snprintf(s->name, sizeof s->name, "e%d", i + 1);
        const cJSON *it;
        if ((it = cJSON_GetObjectItemCaseSensitive(e, "name"))) {
            if (!cJSON_IsString(it)) goto bad_field;
            snprintf(s->name, sizeof s->name, "%s", it->valuestring);
        }
        snprintf(what, sizeof what, "%s: electrode %s", path, s->name);
        it = cJSON_GetObjectItemCaseSensitive(e, "position");
        if (!cJSON_IsString(it)) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"position\" (10-20 name, landmark or \"x,y,z\") is missing", what);
            goto done;
        }
        snprintf(s->position, sizeof s->position, "%s", it->valuestring);
        it = cJSON_GetObjectItemCaseSensitive(e, "current");
        if (!it) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: \"current\" is missing", what);
            goto done;
        }
        if ((st = json_number_or_quantity(it, "A", what, &s->current_A))) goto done;
        if ((st = vp_pad_from_json(e, what, &s->pad))) goto done;
        c->n_el++, i++;
        continue;
    bad_field:
        st = vp_error_set(VP_ERR_FORMAT, "%s: electrode %d has a malformed field (see docs/solver.md for the montage format)",
                          path, i + 1);
        goto done;
    }
done:
    return st;
}

vp_status vp_montage_check(const vp_solve_config *c)
{
    if (c->n_el < 2) return vp_error_set(VP_ERR_ARG, "a montage needs at least two electrodes");
    double sum = 0, big = 0;
    for (int i = 0; i < c->n_el; i++) {
        double I = c->el[i].current_A;
        if (!isfinite(I)) return vp_error_set(VP_ERR_ARG, "electrode %s: the current is not a number", c->el[i].name);
        sum += I;
        big = fmax(big, fabs(I));
    }
    if (big == 0) return vp_error_set(VP_ERR_ARG, "the current is zero: nothing to solve");
    if (fabs(sum) > 1e-9 * big)
        return vp_error_set(VP_ERR_ARG, "the electrode currents sum to %g A, not to zero", sum);
    return VP_OK;
}
