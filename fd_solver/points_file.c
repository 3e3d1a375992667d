/* Named points from JSON or CSV files. JSON: {"landmarks": [{"name": .., "xyz_mm": [x, y, z]}]}
 * (also "positions" or "electrodes" as the list's name), a bare list of such objects, or an object
 * {"name": [x, y, z], ...}. CSV (',' or tab separated): name,x,y,z rows, or SimNIBS cap rows
 * Type,x,y,z,name with Type Electrode, ReferenceElectrode or Fiducial (further columns ignored);
 * '#' starts a comment line and a first row whose coordinates are not numbers is a header. */
#include "points_file.h"

#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define MAX_FILE_BYTES (16 << 20)

void vp_cap_free(vp_cap *cap)
{
    free(cap->name);
    free(cap->xyz);
    free(cap->fiducial);
    memset(cap, 0, sizeof *cap);
}

static vp_status add_point(vp_cap *cap, int **line, int *capacity, const char *path, int lineno, const char *name,
                           const double xyz[3], int fiducial)
{
    const char *where = lineno ? ":" : "";
    char ln[16] = "";
    if (lineno) snprintf(ln, sizeof ln, "%d", lineno);
    if (!name[0]) return vp_error_set(VP_ERR_FORMAT, "%s%s%s: a point without a name", path, where, ln);
    if (strlen(name) >= VP_NAME_MAX)
        return vp_error_set(VP_ERR_FORMAT, "%s%s%s: name '%s' is longer than %d characters", path, where, ln, name,
                            VP_NAME_MAX - 1);
    for (int a = 0; a < 3; a++)
        if (!isfinite(xyz[a]))
            return vp_error_set(VP_ERR_FORMAT, "%s%s%s: '%s' has a coordinate that is not a finite number", path, where,
                                ln, name);
    /* a cap may name a position both as a fiducial and as an electrode (SimNIBS: Nz, Iz) */
    for (int i = 0; i < cap->n; i++)
        if (strcasecmp(cap->name[i], name) == 0 && cap->fiducial[i] == fiducial)
            return vp_error_set(VP_ERR_FORMAT, "%s%s%s: '%s' is given twice", path, where, ln, name);
    if (cap->n == *capacity) {
        int nc = *capacity ? 2 * *capacity : 64;
        char(*nm)[VP_NAME_MAX] = realloc(cap->name, (size_t)nc * sizeof *nm);
        if (nm) cap->name = nm;
        double(*x)[3] = realloc(cap->xyz, (size_t)nc * sizeof *x);
        if (x) cap->xyz = x;
        int *f = realloc(cap->fiducial, (size_t)nc * sizeof *f);
        if (f) cap->fiducial = f;
        int *l = realloc(*line, (size_t)nc * sizeof *l);
        if (l) *line = l;
        if (!nm || !x || !f || !l) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
        *capacity = nc;
    }
    snprintf(cap->name[cap->n], VP_NAME_MAX, "%s", name);
    memcpy(cap->xyz[cap->n], xyz, sizeof(double) * 3);
    cap->fiducial[cap->n] = fiducial;
    (*line)[cap->n] = lineno;
    cap->n++;
    return VP_OK;
}

/* ---- JSON ---- */

static int json_xyz(const cJSON *a, double xyz[3])
{
    if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) != 3) return 0;
    for (int i = 0; i < 3; i++) {
        const cJSON *c = cJSON_GetArrayItem(a, i);
        /* null (NaN written by a JSON encoder) is a coordinate, but not a finite one */
        if (cJSON_IsNull(c)) xyz[i] = NAN;
        else if (cJSON_IsNumber(c)) xyz[i] = c->valuedouble;
        else return 0;
    }
    return 1;
}

static vp_status read_json(const char *text, const char *path, vp_cap *cap, int **line)
{
    cJSON *root = cJSON_Parse(text);
    if (!root) return vp_error_set(VP_ERR_FORMAT, "%s: invalid JSON", path);
    int capacity = 0;
    vp_status st = VP_OK;
    const cJSON *list = root;
    if (cJSON_IsObject(root)) {
        static const char *const keys[3] = {"landmarks", "positions", "electrodes"};
        list = NULL;
        for (int k = 0; k < 3 && !list; k++) list = cJSON_GetObjectItemCaseSensitive(root, keys[k]);
        if (!list) {
            /* {"nasion": [x, y, z], ...} */
            const cJSON *m;
            cJSON_ArrayForEach(m, root)
            {
                double xyz[3];
                if (!json_xyz(m, xyz)) {
                    st = vp_error_set(VP_ERR_FORMAT, "%s: \"%s\" is not [x, y, z] in mm", path, m->string);
                    break;
                }
                if ((st = add_point(cap, line, &capacity, path, 0, m->string, xyz, 0))) break;
            }
            cJSON_Delete(root);
            return st;
        }
    }
    if (!cJSON_IsArray(list)) {
        cJSON_Delete(root);
        return vp_error_set(VP_ERR_FORMAT, "%s: expected a list of {\"name\", \"xyz_mm\"} objects", path);
    }
    const cJSON *e;
    int i = 0;
    cJSON_ArrayForEach(e, list)
    {
        i++;
        const cJSON *name = cJSON_GetObjectItemCaseSensitive(e, "name");
        const cJSON *p = cJSON_GetObjectItemCaseSensitive(e, "xyz_mm");
        if (!p) p = cJSON_GetObjectItemCaseSensitive(e, "xyz");
        double xyz[3];
        if (!cJSON_IsString(name) || !json_xyz(p, xyz)) {
            st = vp_error_set(VP_ERR_FORMAT, "%s: entry %d needs \"name\" and \"xyz_mm\": [x, y, z]", path, i);
            break;
        }
        const cJSON *type = cJSON_GetObjectItemCaseSensitive(e, "type");
        int fid = cJSON_IsString(type) && strcasecmp(type->valuestring, "fiducial") == 0;
        if ((st = add_point(cap, line, &capacity, path, 0, name->valuestring, xyz, fid))) break;
    }
    cJSON_Delete(root);
    return st;
}

/* ---- CSV ---- */

static char *trim(char *s)
{
    while (isspace((unsigned char)*s)) s++;
    size_t n = strlen(s);
    while (n && isspace((unsigned char)s[n - 1])) s[--n] = '\0';
    /* quoted fields as spreadsheets write them */
    if (n >= 2 && s[0] == '"' && s[n - 1] == '"') s[n - 1] = '\0', s++;
    return s;
}

/* A number field; "nan", "inf" are numbers here (add_point refuses them with a clearer message). */
static int number(const char *s, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    return *s && !*end && errno != ERANGE;
}

static vp_status read_csv(char *text, const char *path, vp_cap *cap, int **line)
{
    int capacity = 0, lineno = 0, rows = 0;
    for (char *ln = text, *next; ln; ln = next) {
        next = strchr(ln, '\n');
        if (next) *next++ = '\0';
        lineno++;
        char *s = trim(ln);
        if (!*s || *s == '#') continue;
        char *f[16];
        int nf = 0;
        for (char *p = s; nf < 16;) {
            char *c = p + strcspn(p, ",\t;");
            int last = *c == '\0';
            *c = '\0';
            f[nf++] = trim(p);
            if (last) break;
            p = c + 1;
        }
        rows++;
        double xyz[3];
        int simnibs = nf >= 5 && (strcasecmp(f[0], "Electrode") == 0 || strcasecmp(f[0], "ReferenceElectrode") == 0 ||
                                  strcasecmp(f[0], "Fiducial") == 0);
        const char *name = simnibs ? f[4] : f[0];
        int ok = nf >= 4 && number(f[1], &xyz[0]) && number(f[2], &xyz[1]) && number(f[3], &xyz[2]);
        double dummy;
        if (!ok && rows == 1 && nf >= 4 && !number(f[1], &dummy) && !number(f[2], &dummy) && !number(f[3], &dummy))
            continue; /* a header row */
        if (!ok || (!simnibs && nf != 4))
            return vp_error_set(VP_ERR_FORMAT, "%s:%d: expected name,x,y,z (mm) or Type,x,y,z,name (SimNIBS)", path,
                                lineno);
        vp_status st = add_point(cap, line, &capacity, path, lineno, name, xyz, simnibs && strcasecmp(f[0], "Fiducial") == 0);
        if (st) return st;
    }
    return VP_OK;
}

vp_status vp_points_read(const char *path, vp_cap *cap, int **line)
{
    memset(cap, 0, sizeof *cap);
    *line = NULL;
    FILE *fp = fopen(path, "rb");
    if (!fp) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    char *text = malloc(MAX_FILE_BYTES + 1);
    size_t len = text ? fread(text, 1, MAX_FILE_BYTES + 1, fp) : 0;
    int err = ferror(fp);
    fclose(fp);
    if (!text) return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
    if (err || len > MAX_FILE_BYTES) {
        free(text);
        return vp_error_set(err ? VP_ERR_IO : VP_ERR_FORMAT, "%s: %s", path, err ? "cannot read" : "larger than 16 MB");
    }
    text[len] = '\0';
    if (strlen(text) != len) {
        free(text);
        return vp_error_set(VP_ERR_FORMAT, "%s: binary data, not a JSON or CSV file of points", path);
    }
    const char *p = text;
    while (isspace((unsigned char)*p)) p++;
    vp_status st = (*p == '{' || *p == '[') ? read_json(p, path, cap, line) : read_csv(text, path, cap, line);
    free(text);
    if (!st && cap->n == 0) st = vp_error_set(VP_ERR_FORMAT, "%s: no points in the file", path);
    if (st) {
        vp_cap_free(cap);
        free(*line), *line = NULL;
    }
    return st;
}
