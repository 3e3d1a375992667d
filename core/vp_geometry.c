/* Sub-voxel tissue geometry: fields, rules, the tissue at a point and the tissue pieces along a
 * segment (level crossings of linearly interpolated fields). */
#include "vp_geometry.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

vp_status vp_geometry_init(vp_geometry *g, const int n[3], double band_mm)
{
    memset(g, 0, sizeof *g);
    for (int a = 0; a < 3; a++) {
        if (n[a] <= 0) return vp_error_set(VP_ERR_ARG, "geometry: grid of %dx%dx%d voxels is empty", n[0], n[1], n[2]);
        g->n[a] = n[a];
        g->nb[a] = (n[a] + VP_LS_DIM - 1) / VP_LS_DIM;
    }
    if (!(band_mm > 0) || !isfinite(band_mm)) return vp_error_set(VP_ERR_ARG, "geometry: band %g mm is not positive", band_mm);
    g->band_mm = band_mm;
    return VP_OK;
}

void vp_geometry_free(vp_geometry *g)
{
    for (int f = 0; f < g->n_field; f++) vp_levelset_free(&g->field[f].ls);
    free(g->field);
    free(g->rule);
    free(g->block_mask);
    memset(g, 0, sizeof *g);
}

void vp_geometry_release_values(vp_geometry *g)
{
    for (int f = 0; f < g->n_field; f++) vp_levelset_free(&g->field[f].ls);
    g->released = 1;
}

vp_status vp_geometry_copy(vp_geometry *dst, const vp_geometry *src)
{
    *dst = *src;
    dst->field = calloc((size_t)src->n_field + 1, sizeof *dst->field);
    dst->rule = malloc(((size_t)src->n_rule + 1) * sizeof *dst->rule);
    size_t nb = (size_t)src->nb[0] * src->nb[1] * src->nb[2];
    dst->block_mask = src->block_mask ? malloc(nb * sizeof *dst->block_mask) : NULL;
    dst->n_field = 0;
    if (!dst->field || !dst->rule || (src->block_mask && !dst->block_mask)) goto oom;
    memcpy(dst->rule, src->rule, (size_t)src->n_rule * sizeof *dst->rule);
    if (src->block_mask) memcpy(dst->block_mask, src->block_mask, nb * sizeof *dst->block_mask);
    for (int f = 0; f < src->n_field; f++) {
        dst->field[f] = src->field[f];
        if (vp_levelset_copy(&dst->field[f].ls, &src->field[f].ls)) goto oom;
        dst->n_field = f + 1;
    }
    return VP_OK;
oom:
    vp_geometry_free(dst);
    return vp_error_set(VP_ERR_MEM, "geometry: out of memory for a copy");
}

vp_status vp_geometry_add_field(vp_geometry *g, const char *name, const int lo[3], const int hi[3], float outside,
                                int *index)
{
    if (g->n_field >= VP_GEOM_MAX_FIELDS)
        return vp_error_set(VP_ERR_ARG, "geometry: more than %d fields", VP_GEOM_MAX_FIELDS);
    if (!name || !name[0] || strlen(name) >= VP_NAME_MAX)
        return vp_error_set(VP_ERR_ARG, "geometry: field name '%s' is empty or too long", name ? name : "");
    if (vp_geometry_find_field(g, name) >= 0) return vp_error_set(VP_ERR_ARG, "geometry: two fields named '%s'", name);
    vp_geom_field *fs = realloc(g->field, ((size_t)g->n_field + 1) * sizeof *fs);
    if (!fs) return vp_error_set(VP_ERR_MEM, "geometry: out of memory");
    g->field = fs;
    vp_geom_field *f = &fs[g->n_field];
    memset(f, 0, sizeof *f);
    snprintf(f->name, sizeof f->name, "%s", name);
    vp_status st = vp_levelset_init(&f->ls, g->n, lo, hi, outside);
    if (st) return st;
    *index = g->n_field++;
    return VP_OK;
}

int vp_geometry_find_field(const vp_geometry *g, const char *name)
{
    for (int f = 0; f < g->n_field; f++)
        if (strcmp(g->field[f].name, name) == 0) return f;
    return -1;
}

vp_status vp_geometry_add_rule(vp_geometry *g, uint16_t tissue, int ncond, const vp_geom_cond *cond)
{
    if (ncond < 0 || ncond > VP_GEOM_MAX_COND)
        return vp_error_set(VP_ERR_ARG, "geometry: a rule has %d conditions (at most %d)", ncond, VP_GEOM_MAX_COND);
    for (int c = 0; c < ncond; c++)
        if (cond[c].field >= g->n_field || !isfinite(cond[c].level_mm))
            return vp_error_set(VP_ERR_ARG, "geometry: rule for tissue %u names field %u of %d or level %g", tissue,
                                cond[c].field, g->n_field, cond[c].level_mm);
    vp_geom_rule *r = realloc(g->rule, ((size_t)g->n_rule + 1) * sizeof *r);
    if (!r) return vp_error_set(VP_ERR_MEM, "geometry: out of memory");
    g->rule = r;
    vp_geom_rule *q = &r[g->n_rule++];
    memset(q, 0, sizeof *q);
    q->tissue = tissue;
    q->ncond = (uint8_t)ncond;
    if (ncond) memcpy(q->cond, cond, (size_t)ncond * sizeof *cond); /* cond may be NULL when ncond is 0 */
    return VP_OK;
}

vp_status vp_geometry_finish(vp_geometry *g, const vp_tissue_table *tissues)
{
    for (int f = 0; f < g->n_field; f++) g->field[f].nlevel = 0;
    for (int r = 0; r < g->n_rule; r++) {
        const vp_geom_rule *q = &g->rule[r];
        if (q->tissue && tissues && !vp_tissue_table_find_id(tissues, q->tissue))
            return vp_error_set(VP_ERR_FORMAT, "geometry: rule %d gives tissue %u, which is not in the tissue table", r + 1,
                                q->tissue);
        for (int c = 0; c < q->ncond; c++) {
            vp_geom_field *f = &g->field[q->cond[c].field];
            int known = 0;
            for (int l = 0; l < f->nlevel; l++) known |= f->level[l] == q->cond[c].level_mm;
            if (known) continue;
            if (f->nlevel == VP_GEOM_MAX_LEVELS)
                return vp_error_set(VP_ERR_ARG, "geometry: field '%s' is compared with more than %d levels", f->name,
                                    VP_GEOM_MAX_LEVELS);
            f->level[f->nlevel++] = q->cond[c].level_mm;
        }
    }
    for (int q = 0; q < g->n_shell && tissues; q++) { /* a shell closes the labels with these ids */
        const vp_geom_shell *sh = &g->shell[q];
        uint16_t bad = vp_tissue_table_find_id(tissues, sh->tissue) ? 0 : sh->tissue;
        for (int t = 0; t < sh->n_inside && !bad; t++)
            if (!vp_tissue_table_find_id(tissues, sh->inside[t])) bad = sh->inside[t];
        if (bad)
            return vp_error_set(VP_ERR_FORMAT, "geometry: shell %d (tissue %u) names tissue %u, which is not in the tissue table",
                                q + 1, sh->tissue, bad);
    }
    size_t nb = (size_t)g->nb[0] * g->nb[1] * g->nb[2];
    free(g->block_mask);
    g->block_mask = calloc(nb ? nb : 1, sizeof *g->block_mask);
    if (!g->block_mask) return vp_error_set(VP_ERR_MEM, "geometry: out of memory for %zu blocks", nb);
    for (int f = 0; f < g->n_field; f++) {
        const vp_levelset *ls = &g->field[f].ls;
        for (int tk = 0; tk < ls->bn[2]; tk++)
            for (int tj = 0; tj < ls->bn[1]; tj++)
                for (int ti = 0; ti < ls->bn[0]; ti++) {
                    size_t t = (size_t)ti + (size_t)ls->bn[0] * ((size_t)tj + (size_t)ls->bn[1] * tk);
                    if (ls->idx[t] < 0) continue;
                    int bi = ls->blo[0] + ti, bj = ls->blo[1] + tj, bk = ls->blo[2] + tk;
                    g->block_mask[(size_t)bi + (size_t)g->nb[0] * ((size_t)bj + (size_t)g->nb[1] * bk)] |= 1ull << f;
                }
    }
    return VP_OK;
}

static inline int cond_holds(const vp_geom_cond *c, const float *v)
{
    return vp_geom_cond_at(c, v[c->field]);
}

uint16_t vp_geometry_tissue(const vp_geometry *g, const float *v)
{
    for (int r = 0; r < g->n_rule; r++) {
        const vp_geom_rule *q = &g->rule[r];
        int ok = 1;
        for (int c = 0; c < q->ncond && ok; c++) ok = cond_holds(&q->cond[c], v);
        if (ok) return q->tissue;
    }
    return 0;
}

void vp_geometry_values(const vp_geometry *g, int i, int j, int k, float *v)
{
    for (int f = 0; f < g->n_field; f++) v[f] = vp_levelset_get(&g->field[f].ls, i, j, k);
}

void vp_geometry_values_at(const vp_geometry *g, const double ijk[3], float *v)
{
    int b[3];
    double w[3];
    for (int a = 0; a < 3; a++) {
        double fl = floor(ijk[a]);
        b[a] = (int)fl;
        w[a] = ijk[a] - fl;
    }
    for (int f = 0; f < g->n_field; f++) {
        const vp_levelset *ls = &g->field[f].ls;
        double s = 0;
        for (int c = 0; c < 8; c++) {
            int di = c & 1, dj = (c >> 1) & 1, dk = c >> 2;
            double wc = (di ? w[0] : 1 - w[0]) * (dj ? w[1] : 1 - w[1]) * (dk ? w[2] : 1 - w[2]);
            if (wc != 0) s += wc * vp_levelset_get(ls, b[0] + di, b[1] + dj, b[2] + dk);
        }
        v[f] = (float)s;
    }
}

int vp_geometry_crosses(const vp_geometry *g, uint64_t mask, const float *va, const float *vb)
{
    while (mask) {
        int f = __builtin_ctzll(mask);
        mask &= mask - 1;
        const vp_geom_field *F = &g->field[f];
        for (int l = 0; l < F->nlevel; l++)
            if ((va[f] > F->level[l]) != (vb[f] > F->level[l])) return 1;
    }
    return 0;
}

int vp_geometry_compose(const vp_geometry *g, const float *va, const float *vb, vp_geom_piece *out)
{
    return vp_geometry_compose_fields(g, g->n_field >= 64 ? ~0ull : (1ull << g->n_field) - 1, va, vb, out);
}

int vp_geometry_compose_fields(const vp_geometry *g, uint64_t fields, const float *va, const float *vb,
                               vp_geom_piece *out)
{
    float s[VP_GEOM_MAX_PIECES + 1];
    int ns = 0;
    for (uint64_t mk = fields; mk; mk &= mk - 1) { /* (in field order, as every field's loop) */
        const int f = __builtin_ctzll(mk);
        const vp_geom_field *F = &g->field[f];
        for (int l = 0; l < F->nlevel; l++) {
            float L = F->level[l];
            if ((va[f] > L) == (vb[f] > L)) continue;
            float t = (L - va[f]) / (vb[f] - va[f]);
            t = t < 0 ? 0 : (t > 1 ? 1 : t);
            if (ns < VP_GEOM_MAX_PIECES - 1) {
                int p = ns++;
                while (p > 0 && s[p - 1] > t) s[p] = s[p - 1], p--; /* insertion: a few crossings at most */
                s[p] = t;
            }
        }
    }
    float v[VP_GEOM_MAX_FIELDS];
    int np = 0;
    float prev = 0;
    for (int q = 0; q <= ns; q++) {
        float next = q < ns ? s[q] : 1.0f;
        if (!(next > prev)) continue; /* two crossings at one point, or one at an end */
        float m = 0.5f * (prev + next);
        for (int f = 0; f < g->n_field; f++) v[f] = va[f] + m * (vb[f] - va[f]);
        uint16_t t = vp_geometry_tissue(g, v);
        float len = next - prev;
        if (np && out[np - 1].tissue == t) out[np - 1].len += len;
        else out[np].tissue = t, out[np].len = len, np++;
        prev = next;
    }
    if (np == 0) { /* a segment of zero length: the tissue at its start */
        out[0].tissue = vp_geometry_tissue(g, va);
        out[0].len = 1;
        np = 1;
    }
    return np;
}

size_t vp_geometry_bytes(const vp_geometry *g)
{
    size_t b = (size_t)g->nb[0] * g->nb[1] * g->nb[2] * sizeof(uint64_t);
    for (int f = 0; f < g->n_field; f++) b += vp_levelset_bytes(&g->field[f].ls);
    return b;
}

void vp_geometry_scale(vp_geometry *g, double s)
{
    const float f = (float)s;
    g->band_mm *= s;
    for (int k = 0; k < g->n_field; k++) {
        vp_geom_field *fd = &g->field[k];
        vp_levelset *ls = &fd->ls;
        for (size_t i = 0; i < ls->n_alloc * 512; i++) ls->val[i] *= f;
        const size_t nb = (size_t)ls->bn[0] * ls->bn[1] * ls->bn[2];
        for (size_t b = 0; b < nb; b++) ls->cval[b] *= f;
        ls->outside *= f;
        for (int l = 0; l < fd->nlevel; l++) fd->level[l] *= f;
    }
    for (int r = 0; r < g->n_rule; r++)
        for (int c = 0; c < g->rule[r].ncond; c++) g->rule[r].cond[c].level_mm *= f;
}

vp_status vp_geometry_add_shell(vp_geometry *g, uint16_t tissue, int n_inside, const uint16_t *inside)
{
    if (g->n_shell >= VP_GEOM_MAX_SHELLS || n_inside < 0 || n_inside > VP_GEOM_MAX_INSIDE || !tissue)
        return vp_error_set(VP_ERR_ARG, "geometry: shell of tissue %u enclosing %d tissues (at most %d shells of %d)",
                            tissue, n_inside, VP_GEOM_MAX_SHELLS, VP_GEOM_MAX_INSIDE);
    vp_geom_shell *s = &g->shell[g->n_shell++];
    memset(s, 0, sizeof *s);
    s->tissue = tissue;
    s->n_inside = (uint16_t)n_inside;
    if (n_inside) memcpy(s->inside, inside, (size_t)n_inside * sizeof *inside);
    return VP_OK;
}

void vp_geometry_labels_slice(const vp_geometry *g, int k, uint16_t *lab)
{
    float vals[VP_GEOM_MAX_FIELDS];
    for (int j = 0; j < g->n[1]; j++) {
        uint16_t *row = lab + (size_t)g->n[0] * j;
        int cached_block = -1;
        uint16_t cached = 0;
        for (int i = 0; i < g->n[0]; i++) {
            if (vp_geometry_mask(g, i, j, k) == 0) { /* every field constant over the block */
                if (i >> VP_LS_LOG2 != cached_block) {
                    vp_geometry_values(g, i, j, k, vals);
                    cached = vp_geometry_tissue(g, vals);
                    cached_block = i >> VP_LS_LOG2;
                }
                row[i] = cached;
            } else {
                vp_geometry_values(g, i, j, k, vals);
                row[i] = vp_geometry_tissue(g, vals);
            }
        }
    }
}
