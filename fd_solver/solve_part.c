/* The solve's label volume read box by box (solve_part.h): what is global (the domain's grid,
 * the pads' cells, the conducting box and its planes, from which the DMDA is split) is placed by
 * rank 0 and counted by the ranks together (solve_part_place.c) and shared; every rank then
 * holds only the box of the domain its sub-box system is built from, read from the file by box
 * (OpenVDB reads only the leaves that meet it), and after the solves the box of its own part of
 * the grid, kept for the fields and metrics. */
#include "solve_part.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solve_box.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_petsc.h"
#include "vp_petsc_out.h" /* vp_petsc_sum */

/* Cells a box holds beyond the sub-box asked for: the face code's ring of neighbours and the
 * level sets beside the sub-box's outermost faces (whose conductances are not used, vp_petsc_box,
 * but must be computed from cells that exist). */
#define PART_PAD 2

struct vp_solve_part {
    const vp_labels_source *src;
    int vdims[3];         /* the volume's grid */
    int margin, use_geo, has_regions;
    int clo[3], chi[3];   /* the conducting box (domain cells, inclusive) and its planes */
    size_t *planes[3];
    /* this rank's box of the domain: cells blo .. blo + box.grid.n - 1 */
    int has_box, blo[3];
    vp_domain box;
    vp_labels read;       /* what was read for it (ranks other than 0) */
    /* the reads, for the log */
    int rlo[3], rhi[3];   /* the volume's cells of the last read (rhi < rlo: none) */
    double read_mb, read_s, read_cpu_s;
    int n_reads;
    double read_s0, read_cpu_s0; /* read_s, read_cpu_s when the solves' reads were logged */
    int place_reads;      /* the placement's reads (vp_solve_part_placed), kept apart from the solves' */
    double place_mb, place_s, place_cpu_s;
    /* after the solves: the box the field and metric code reads (vp_solve_domain_view), its cell
     * 0 at domain cell olo, and what was read for it; has_out on every rank once kept */
    int has_out, olo[3];
    vp_domain out;
    vp_labels out_read;
    vp_domain whole;      /* rank 0: the whole domain, while its whole view is asked for, */
    vp_labels whole_read; /* and the whole file read again for it (its geometry) */
};

/* The rules as they act on one block of the fields (8^3 voxels; blk[f] its values of field f, or
 * NULL where f is cst[f] throughout): a condition that holds at all of the block's voxels is
 * dropped, a rule with a condition that holds at none of them is dropped, and the list ends at
 * the first rule left without a condition, whose tissue (*rest; 0 when there is none) is then
 * that of every voxel where no rule before it holds. The first rule of kept[0 .. n - 1] whose
 * conditions hold at a voxel gives its tissue, as vp_geometry_tissue does from all the rules; n
 * is 0 where the block is one tissue. A condition on a field with a NaN in the block is kept. */
static int block_rules(const vp_geometry *geo, const float *const *blk, const float *cst, vp_geom_rule *kept,
                       uint16_t *rest)
{
    float mn[VP_GEOM_MAX_FIELDS], mx[VP_GEOM_MAX_FIELDS];
    uint8_t num[VP_GEOM_MAX_FIELDS]; /* 1: no NaN among the block's values, or one value */
    for (int f = 0; f < geo->n_field; f++) {
        if (!blk[f]) { /* (a NaN constant holds no condition, as the comparisons below find) */
            mn[f] = mx[f] = cst[f], num[f] = 1;
            continue;
        }
        const float *b = blk[f];
        float lo = b[0], hi = b[0];
        int ok = 1;
        for (int x = 0; x < VP_LS_VOXELS; x++) {
            lo = b[x] < lo ? b[x] : lo, hi = b[x] > hi ? b[x] : hi;
            ok &= b[x] == b[x];
        }
        mn[f] = lo, mx[f] = hi, num[f] = (uint8_t)ok;
    }
    int n = 0;
    *rest = 0;
    for (int r = 0; r < geo->n_rule; r++) {
        const vp_geom_rule *q = &geo->rule[r];
        vp_geom_rule k = {q->tissue, 0, {{0, 0, 0.0f}}};
        int never = 0;
        for (int c = 0; c < q->ncond && !never; c++) {
            const vp_geom_cond *d = &q->cond[c];
            const int f = d->field;
            /* "above" holds everywhere when the least value is above the level and nowhere when
             * the largest is not ("below" the other way round) */
            const int all = num[f] && vp_geom_cond_at(d, d->above ? mn[f] : mx[f]);
            const int none = num[f] && !vp_geom_cond_at(d, d->above ? mx[f] : mn[f]);
            if (none) never = 1;
            else if (!all) k.cond[k.ncond++] = *d;
        }
        if (never) continue;
        if (!k.ncond) {
            *rest = q->tissue;
            break;
        }
        kept[n++] = k;
    }
    return n;
}

void vp_solve_geometry_tissues(const vp_geometry *geo, vp_domain *dom)
{
    const vp_grid *g = &dom->grid;
    const int *off = dom->off;
    const int dims[3] = {g->nx, g->ny, g->nz};
    /* block by block of the fields (8^3 voxels): a block without a varying field keeps the
     * labels, and in the others every field's block is looked up once, not once per voxel */
    int blo[3], bhi[3];
    for (int a = 0; a < 3; a++) {
        int lo = off[a] < 0 ? 0 : off[a], hi = off[a] + dims[a] - 1;
        if (hi > geo->n[a] - 1) hi = geo->n[a] - 1;
        blo[a] = lo >> VP_LS_LOG2, bhi[a] = hi < lo ? blo[a] - 1 : hi >> VP_LS_LOG2;
    }
    const int nbj = bhi[1] - blo[1] + 1, nbk = bhi[2] - blo[2] + 1;
    if (bhi[0] < blo[0] || nbj <= 0 || nbk <= 0) return;
#pragma omp parallel
    {
        /* each thread's rules of the block at hand (block_rules); without that memory every voxel
         * goes through all the rules */
        vp_geom_rule *kept = malloc(((size_t)geo->n_rule + 1) * sizeof *kept);
#pragma omp for schedule(dynamic, 1)
        for (int bjk = 0; bjk < nbj * nbk; bjk++) {
            const int bj = blo[1] + bjk % nbj, bk = blo[2] + bjk / nbj;
            float vals[VP_GEOM_MAX_FIELDS], cst[VP_GEOM_MAX_FIELDS];
            const float *blk[VP_GEOM_MAX_FIELDS];
            for (int bi = blo[0]; bi <= bhi[0]; bi++) {
                const int P0[3] = {bi << VP_LS_LOG2, bj << VP_LS_LOG2, bk << VP_LS_LOG2};
                if (!vp_geometry_mask(geo, P0[0], P0[1], P0[2])) continue;
                for (int f = 0; f < geo->n_field; f++) blk[f] = vp_levelset_block(&geo->field[f].ls, bi, bj, bk, &cst[f]);
                uint16_t t = 0;
                const int nk = kept ? block_rules(geo, blk, cst, kept, &t) : -1;
                const int one = nk == 0;
                int lo[3], hi[3]; /* the block's voxels in the domain and the geometry's grid */
                for (int a = 0; a < 3; a++) {
                    lo[a] = P0[a] > off[a] ? P0[a] : off[a];
                    hi[a] = P0[a] + VP_LS_DIM - 1;
                    if (hi[a] > off[a] + dims[a] - 1) hi[a] = off[a] + dims[a] - 1;
                    if (hi[a] > geo->n[a] - 1) hi[a] = geo->n[a] - 1;
                }
                for (int pk = lo[2]; pk <= hi[2]; pk++)
                    for (int pj = lo[1]; pj <= hi[1]; pj++) {
                        uint16_t *row = dom->labels + vp_grid_index(g, 0, pj - off[1], pk - off[2]);
                        if (one) {
                            for (int pi = lo[0]; pi <= hi[0]; pi++) row[pi - off[0]] = t;
                            continue;
                        }
                        for (int pi = lo[0]; pi <= hi[0]; pi++) {
                            const int x = (pi & 7) + 8 * ((pj & 7) + 8 * (pk & 7));
                            if (nk < 0) {
                                for (int f = 0; f < geo->n_field; f++) vals[f] = blk[f] ? blk[f][x] : cst[f];
                                row[pi - off[0]] = vp_geometry_tissue(geo, vals);
                                continue;
                            }
                            /* the kept conditions are on fields that vary in the block */
                            uint16_t tv = t;
                            for (int r = 0; r < nk; r++) {
                                int ok = 1;
                                for (int c = 0; c < kept[r].ncond && ok; c++) {
                                    const vp_geom_cond *d = &kept[r].cond[c];
                                    ok = vp_geom_cond_at(d, blk[d->field][x]);
                                }
                                if (ok) {
                                    tv = kept[r].tissue;
                                    break;
                                }
                            }
                            row[pi - off[0]] = tv;
                        }
                    }
            }
        }
        free(kept);
    }
}

int vp_solve_part_wanted(const vp_solve_config *c)
{
    return c->source && c->backend == VP_BACKEND_PETSC && vp_petsc_size() > 1;
}

/* The pads' cells (domain grid indices) inside d, a box of the domain whose cell 0 is domain
 * cell lo, labelled as pads. */
static void paint_pads(const vp_solution *sol, vp_domain *d, const int lo[3])
{
    const vp_grid *g = &sol->dom.grid, *b = &d->grid;
    for (int e = 0; e < sol->n_el; e++)
        for (size_t i = 0; i < sol->el[e].pad.n_pad; i++) {
            const size_t c = sol->el[e].pad.pad[i];
            const int q[3] = {(int)(c % (size_t)g->nx) - lo[0], (int)(c / (size_t)g->nx % (size_t)g->ny) - lo[1],
                              (int)(c / ((size_t)g->nx * (size_t)g->ny)) - lo[2]};
            if (q[0] >= 0 && q[1] >= 0 && q[2] >= 0 && q[0] < b->nx && q[1] < b->ny && q[2] < b->nz)
                d->labels[vp_grid_index(b, q[0], q[1], q[2])] = sol->dom.pad_id;
        }
}

/* What rank 0 sends before the pads' arrays. */
typedef struct {
    vp_grid grid;
    int off[3], vdims[3], margin, use_geo, has_regions;
    uint16_t pad_id;
} share_head;

typedef struct {
    double position_mm[3];
    vp_pad pad; /* its arrays' pointers are rank 0's: replaced on the others */
    int outer_is_contact, has_half;
} share_el;

/* A rank's failure to allocate, known to every rank (collective). */
static vp_status all_alloc(int ok, const char *what)
{
    return vp_petsc_agree(ok ? VP_OK : vp_error_set(VP_ERR_MEM, "solve: out of memory for %s", what));
}

static vp_status share_electrode(vp_solution *sol, int e, int root)
{
    vp_electrode_state *es = &sol->el[e];
    share_el s;
    memset(&s, 0, sizeof s);
    if (root) memcpy(s.position_mm, es->position_mm, sizeof s.position_mm), s.pad = es->pad,
              s.outer_is_contact = es->pad.outer == es->pad.contact, s.has_half = es->outer_half != NULL;
    vp_status st = vp_petsc_bcast(&s, sizeof s);
    if (st) return st;
    vp_pad *p = &es->pad;
    if (!root) {
        memcpy(es->position_mm, s.position_mm, sizeof s.position_mm);
        *p = s.pad;
        p->pad = malloc((p->n_pad + 1) * sizeof *p->pad);
        p->contact = malloc((p->n_contact + 1) * sizeof *p->contact);
        p->outer = s.outer_is_contact ? p->contact : malloc((p->n_outer + 1) * sizeof *p->outer);
        es->outer_id = malloc((p->n_outer + 1) * sizeof *es->outer_id);
        if (s.has_half) es->outer_half = malloc((p->n_outer + 1) * sizeof *es->outer_half);
    }
    /* rank 0's arrays are the pad code's: an empty one may be NULL (no pad cells at
     * --pad-thickness 0) */
    if ((st = all_alloc(root || (p->pad && p->contact && p->outer && es->outer_id && (!s.has_half || es->outer_half)),
                        "the pads")))
        return st;
    if (s.has_half && (st = vp_petsc_bcast(es->outer_half, p->n_outer * sizeof *es->outer_half))) return st;
    if ((st = vp_petsc_bcast(p->pad, p->n_pad * sizeof *p->pad)) ||
        (st = vp_petsc_bcast(p->contact, p->n_contact * sizeof *p->contact)) ||
        (!s.outer_is_contact && (st = vp_petsc_bcast(p->outer, p->n_outer * sizeof *p->outer))))
        return st;
    return vp_petsc_bcast(es->outer_id, p->n_outer * sizeof *es->outer_id);
}

vp_status vp_solve_part_open(vp_solution *sol, const vp_solve_config *c, const int vdims[3], int margin, int use_geo,
                             int has_regions)
{
    struct vp_solve_part *p = sol->part ? sol->part : (sol->part = calloc(1, sizeof *sol->part));
    if (!p) return vp_error_set(VP_ERR_MEM, "solve: out of memory for the box read");
    p->src = c->source;
    memcpy(p->vdims, vdims, sizeof p->vdims);
    p->margin = margin, p->use_geo = use_geo, p->has_regions = has_regions;
    return VP_OK;
}

vp_status vp_solve_part_share(vp_solution *sol, const vp_solve_config *c, vp_status st)
{
    if ((st = vp_petsc_agree(st))) return st;
    const int root = vp_petsc_rank() == 0;
    share_head h;
    memset(&h, 0, sizeof h);
    if (root) {
        const struct vp_solve_part *p = sol->part;
        h.grid = sol->dom.grid, h.pad_id = sol->dom.pad_id, h.margin = p->margin, h.use_geo = p->use_geo;
        h.has_regions = p->has_regions;
        memcpy(h.off, sol->dom.off, sizeof h.off), memcpy(h.vdims, p->vdims, sizeof h.vdims);
    }
    if ((st = vp_petsc_bcast(&h, sizeof h))) return st;
    sol->dom.grid = h.grid, sol->dom.pad_id = h.pad_id;
    memcpy(sol->dom.off, h.off, sizeof h.off);
    if ((st = all_alloc(!vp_solve_part_open(sol, c, h.vdims, h.margin, h.use_geo, h.has_regions), "the box read")))
        return st;
    for (int e = 0; e < sol->n_el && !st; e++) st = share_electrode(sol, e, root);
    return st;
}

void vp_solve_part_set_conducting(vp_solution *sol, const int lo[3], const int hi[3], size_t *planes[3])
{
    struct vp_solve_part *p = sol->part;
    memcpy(p->clo, lo, sizeof p->clo), memcpy(p->chi, hi, sizeof p->chi);
    for (int a = 0; a < 3; a++) free(p->planes[a]), p->planes[a] = planes[a];
}

void vp_solve_part_conducting(const vp_solution *sol, int lo[3], int hi[3], size_t *planes[3])
{
    const struct vp_solve_part *p = sol->part;
    memcpy(lo, p->clo, sizeof p->clo), memcpy(hi, p->chi, sizeof p->chi);
    for (int a = 0; a < 3 && planes; a++) {
        const size_t n = (size_t)(hi[a] - lo[a] + 1);
        if ((planes[a] = malloc(n * sizeof *planes[a]))) memcpy(planes[a], p->planes[a], n * sizeof *planes[a]);
    }
}

static void drop_box(struct vp_solve_part *p)
{
    vp_domain_free(&p->box);
    vp_labels_free(&p->read);
    p->has_box = 0;
}

void vp_solve_part_drop(vp_solution *sol)
{
    drop_box(sol->part);
}

/* lo .. lo + n - 1 grown to hold the rank's output box too, once the DMDA gives it (a clipped
 * read walks the whole file whatever the box's size, docs/scaling.md: one read, not two). */
static void widen_to_output(const vp_solution *sol, int lo[3], int n[3])
{
    int olo[3], ohi[3], wlo[3], wn[3], empty;
    if (vp_solve_output_box(sol, olo, ohi, wlo, wn, &empty)) {
        vp_error_clear(); /* no DMDA yet: the box asked for only */
        return;
    }
    for (int a = 0; a < 3 && !empty; a++) {
        const int hi = lo[a] + n[a] > wlo[a] + wn[a] ? lo[a] + n[a] : wlo[a] + wn[a];
        lo[a] = lo[a] < wlo[a] ? lo[a] : wlo[a], n[a] = hi - lo[a];
    }
}

vp_status vp_solve_part_box(vp_solution *sol, const int ask_lo[3], const int ask_n[3], const vp_domain **dom,
                            const vp_geometry **geo, int plo[3])
{
    struct vp_solve_part *p = sol->part;
    int lo[3], n[3];
    memcpy(lo, ask_lo, sizeof lo), memcpy(n, ask_n, sizeof n);
    const vp_grid *g = &sol->dom.grid;
    const int dims[3] = {g->nx, g->ny, g->nz};
    int held = p->has_box;
    const int bn0[3] = {p->box.grid.nx, p->box.grid.ny, p->box.grid.nz};
    for (int a = 0; a < 3 && held; a++) held = lo[a] >= p->blo[a] && lo[a] + n[a] <= p->blo[a] + bn0[a];
    if (!held) {
        const double t0 = vp_time_now(), c0 = vp_fd_cpu_now();
        drop_box(p);
        widen_to_output(sol, lo, n);
        int bhi[3], rlo[3], rhi[3], empty = 0;
        for (int a = 0; a < 3; a++) {
            p->blo[a] = lo[a] - PART_PAD < 0 ? 0 : lo[a] - PART_PAD;
            bhi[a] = lo[a] + n[a] + PART_PAD > dims[a] ? dims[a] : lo[a] + n[a] + PART_PAD;
            /* the volume's cells under the box (the domain's margin may reach past the volume) */
            rlo[a] = p->blo[a] + sol->dom.off[a] < 0 ? 0 : p->blo[a] + sol->dom.off[a];
            rhi[a] = bhi[a] - 1 + sol->dom.off[a] > p->vdims[a] - 1 ? p->vdims[a] - 1 : bhi[a] - 1 + sol->dom.off[a];
            rlo[a] &= ~(VP_LS_DIM - 1); /* a volume's geometry is read in whole 8^3 blocks */
            empty |= rhi[a] < rlo[a];
        }
        /* every rank reads its box of the file, rank 0 too: no rank holds the whole volume
         * (solve_part_place.c) */
        const vp_labels *src = &p->read;
        int src_lo[3]; /* the volume's cell of src's cell 0 */
        memcpy(src_lo, rlo, sizeof src_lo);
        vp_status st = empty ? VP_OK : p->src->read(p->src->ctx, rlo, rhi, &p->read);
        vp_domain *b = &p->box;
        b->grid = *g;
        b->grid.nx = bhi[0] - p->blo[0], b->grid.ny = bhi[1] - p->blo[1], b->grid.nz = bhi[2] - p->blo[2];
        for (int a = 0; a < 3; a++) {
            b->grid.origin_mm[a] = g->origin_mm[a] + p->blo[a] * g->spacing_mm[a];
            b->off[a] = p->blo[a] + sol->dom.off[a] - src_lo[a]; /* box cell + off: src's cell */
        }
        b->pad_id = sol->dom.pad_id;
        const size_t nc = vp_grid_count(&b->grid);
        if (!st && (!(b->labels = vp_calloc_huge(nc, sizeof *b->labels)) ||
                    (p->has_regions && !(b->regions = vp_calloc_huge(nc, sizeof *b->regions)))))
            st = vp_error_set(VP_ERR_MEM, "solve: out of memory for a box of %zu cells", nc);
        if (st) {
            drop_box(p);
            return st;
        }
        if (!empty) {
            const vp_grid *sg = &src->grid;
            /* the labels and regions of the body's box, as vp_domain_build copies them (its margin
             * stays air); the geometry's tissues on every cell of the volume, as on the whole domain */
            int c0[3], c1[3], none = 0; /* the volume's cells to copy */
            for (int a = 0; a < 3; a++) {
                const int body0 = p->margin + sol->dom.off[a], body1 = dims[a] - p->margin - 1 + sol->dom.off[a];
                c0[a] = p->blo[a] + sol->dom.off[a] > body0 ? p->blo[a] + sol->dom.off[a] : body0;
                c1[a] = rhi[a] < body1 ? rhi[a] : body1;
                none |= c1[a] < c0[a];
            }
            for (int k = c0[2]; k <= c1[2] && !none; k++)
                for (int j = c0[1]; j <= c1[1]; j++) {
                    const size_t s = vp_grid_index(sg, c0[0] - src_lo[0], j - src_lo[1], k - src_lo[2]);
                    const size_t d = vp_grid_index(&b->grid, c0[0] - sol->dom.off[0] - p->blo[0], j - sol->dom.off[1] - p->blo[1],
                                                   k - sol->dom.off[2] - p->blo[2]);
                    const size_t len = (size_t)(c1[0] - c0[0] + 1);
                    memcpy(b->labels + d, src->labels + s, len * sizeof *b->labels);
                    if (b->regions && src->regions) memcpy(b->regions + d, src->regions + s, len * sizeof *b->regions);
                }
            if (p->use_geo && src->geometry) vp_solve_geometry_tissues(src->geometry, b);
        }
        paint_pads(sol, b, p->blo);
        p->has_box = 1, p->n_reads++;
        memcpy(p->rlo, rlo, sizeof rlo), memcpy(p->rhi, rhi, sizeof rhi);
        if (!empty) {
            const double cells = (double)(rhi[0] - rlo[0] + 1) * (rhi[1] - rlo[1] + 1) * (rhi[2] - rlo[2] + 1);
            p->read_mb += cells * 2 * (1 + (p->read.regions != NULL)) / 1e6;
            const vp_geometry *rg = p->read.geometry;
            for (int f = 0; rg && f < rg->n_field; f++) p->read_mb += rg->field[f].ls.n_alloc * 512.0 * sizeof(float) / 1e6;
            /* copied into the box: only the level sets are read again (by the faces) */
            free(p->read.labels), free(p->read.regions);
            p->read.labels = p->read.regions = NULL;
        }
        p->read_s += vp_time_now() - t0, p->read_cpu_s += vp_fd_cpu_now() - c0;
        if (empty) p->rhi[0] = p->rlo[0] - 1;
    }
    *dom = &p->box;
    *geo = p->use_geo ? p->read.geometry : NULL;
    memcpy(plo, p->blo, sizeof p->blo);
    return VP_OK;
}

static double peak_mb(void)
{
    return vp_memory_status_mb("VmHWM:");
}

/* One rank's read for rank 0's log. */
typedef struct {
    int rlo[3], rhi[3], n_reads;
    double read_mb, read_s, read_cpu_s, peak_mb;
} read_note;

/* Every rank's note (n bytes each) on rank 0 (NULL on the others, or without memory). */
static void *gather_notes(const void *me, size_t n)
{
    char *all = vp_petsc_rank() == 0 ? calloc((size_t)vp_petsc_size(), n) : NULL;
    char dummy[sizeof(read_note) + 64];
    if (vp_petsc_gather_bytes(me, n, all ? (void *)all : (void *)dummy)) free(all), all = NULL;
    return all;
}

void vp_solve_part_log_reads(const vp_solution *sol)
{
    struct vp_solve_part *p = sol->part;
    p->read_s0 = p->read_s, p->read_cpu_s0 = p->read_cpu_s;
    read_note me = {{p->rlo[0], p->rlo[1], p->rlo[2]}, {p->rhi[0], p->rhi[1], p->rhi[2]}, p->n_reads,
                    p->read_mb, p->read_s, p->read_cpu_s, peak_mb()};
    read_note *all = gather_notes(&me, sizeof me);
    for (int r = 0; all && r < vp_petsc_size(); r++) {
        const read_note *q = &all[r];
        if (q->rhi[0] < q->rlo[0])
            vp_log_debug("solve: rank %d read nothing of the labels (its box is air), peak %.0f MB", r, q->peak_mb);
        else
            vp_log_debug("solve: rank %d read cells %d..%d x %d..%d x %d..%d of the labels (%.1f MB of labels, regions and "
                         "level sets, %d read(s), %.2f s, %.2f s CPU), peak %.0f MB during the solves",
                         r, q->rlo[0], q->rhi[0], q->rlo[1], q->rhi[1], q->rlo[2], q->rhi[2], q->read_mb, q->n_reads,
                         q->read_s, q->read_cpu_s, q->peak_mb);
    }
    free(all);
}

void vp_solve_part_placed(vp_solution *sol)
{
    struct vp_solve_part *p = sol->part;
    drop_box(p);
    /* the placement's reads (rank 0's pads, every rank's planes) apart from the solves' */
    p->place_reads += p->n_reads, p->place_mb += p->read_mb, p->place_s += p->read_s, p->place_cpu_s += p->read_cpu_s;
    p->n_reads = 0, p->read_mb = p->read_s = p->read_cpu_s = 0;
    p->rhi[0] = p->rlo[0] - 1;
    read_note me = {{0, 0, 0}, {0, 0, 0}, p->place_reads, p->place_mb, p->place_s, p->place_cpu_s, peak_mb()};
    read_note *all = gather_notes(&me, sizeof me);
    for (int r = 0; all && r < vp_petsc_size(); r++)
        vp_log_debug("solve: rank %d placed the domain from %d box read(s) of the labels (%.1f MB of labels, regions and "
                     "level sets, %.2f s, %.2f s CPU), peak %.0f MB",
                     r, all[r].n_reads, all[r].read_mb, all[r].read_s, all[r].read_cpu_s, all[r].peak_mb);
    free(all);
}

/* One rank's box after the solves for rank 0's log. */
typedef struct {
    int lo[3], n[3], n_reads;
    double read_s, read_cpu_s, rss_mb;
} held_note;

void vp_solve_part_keep(vp_solution *sol)
{
    struct vp_solve_part *p = sol->part;
    vp_domain_free(&p->out);
    vp_labels_free(&p->out_read);
    held_note me;
    memset(&me, 0, sizeof me);
    if (p->has_box) {
        p->out = p->box, p->out_read = p->read;
        memcpy(p->olo, p->blo, sizeof p->olo);
        memset(&p->box, 0, sizeof p->box), memset(&p->read, 0, sizeof p->read);
        p->has_box = 0;
        memcpy(me.lo, p->olo, sizeof me.lo);
        me.n[0] = p->out.grid.nx, me.n[1] = p->out.grid.ny, me.n[2] = p->out.grid.nz;
    }
    p->has_out = 1;
    /* the time of the output box's read: what vp_solve_part_box added since the log of the reads */
    me.read_s = p->read_s - p->read_s0, me.read_cpu_s = p->read_cpu_s - p->read_cpu_s0, me.rss_mb = vp_memory_status_mb("VmRSS:");
    me.n_reads = p->n_reads;
    held_note *all = gather_notes(&me, sizeof me);
    const vp_grid *g = &sol->dom.grid;
    for (int r = 0; all && r < vp_petsc_size(); r++) {
        const held_note *q = &all[r];
        const double cells = (double)q->n[0] * q->n[1] * q->n[2];
        vp_log_debug("solve: rank %d holds cells %d..%d x %d..%d x %d..%d of the domain after the solves (%.0f of the grid's "
                     "%zu cells; taken in %.2f s, %.2f s CPU; %d read(s) of the file in all), resident %.0f MB",
                     r, q->lo[0], q->lo[0] + q->n[0] - 1, q->lo[1], q->lo[1] + q->n[1] - 1, q->lo[2], q->lo[2] + q->n[2] - 1,
                     cells, vp_grid_count(g), q->read_s, q->read_cpu_s, q->n_reads, q->rss_mb);
    }
    free(all);
}

const vp_domain *vp_solve_domain_view(const vp_solution *sol, const vp_geometry **geo, int lo[3])
{
    const struct vp_solve_part *p = sol->part;
    if (sol->dom.labels || !p) {
        *geo = sol->geo;
        lo[0] = lo[1] = lo[2] = 0;
        return &sol->dom;
    }
    *geo = p->use_geo ? p->out_read.geometry : NULL;
    memcpy(lo, p->olo, sizeof p->olo);
    return &p->out;
}

vp_status vp_solve_part_whole_domain(const vp_solution *sol, const vp_domain **dom, const vp_geometry **geo)
{
    struct vp_solve_part *p = sol->part;
    vp_domain *d = &p->whole;
    if (vp_petsc_rank() != 0) return vp_error_set(VP_ERR_INTERNAL, "solve: the whole domain asked of a rank other than 0");
    if (!d->labels) {
        /* the whole file read again (no rank kept it through the solves) and taken into the
         * domain, as the placement built it */
        const int lo[3] = {0, 0, 0}, hi[3] = {p->vdims[0] - 1, p->vdims[1] - 1, p->vdims[2] - 1};
        vp_labels *w = &p->whole_read;
        vp_status st = p->src->read(p->src->ctx, lo, hi, w);
        if (!st) st = vp_domain_build_taking(w, p->margin, sol->dom.pad_id, d);
        if (!st && (d->grid.nx != sol->dom.grid.nx || d->grid.ny != sol->dom.grid.ny || d->grid.nz != sol->dom.grid.nz ||
                    memcmp(d->off, sol->dom.off, sizeof d->off)))
            st = vp_error_set(VP_ERR_INTERNAL, "solve: the whole domain built again is not the one placed");
        if (st) {
            vp_solve_part_whole_free(p);
            return st;
        }
        vp_labels_free_voxels(w); /* what the domain did not take (its margin past the volume) */
        free(d->owner), d->owner = NULL;
        if (p->use_geo) vp_solve_geometry_tissues(w->geometry, d);
        paint_pads(sol, d, (const int[3]){0, 0, 0});
    }
    *dom = d;
    *geo = p->use_geo ? p->whole_read.geometry : NULL;
    return VP_OK;
}

void vp_solve_part_whole_free(struct vp_solve_part *p)
{
    if (p) vp_domain_free(&p->whole), vp_labels_free(&p->whole_read);
}

int vp_solve_part_lowest(const vp_solution *sol, const uint8_t *is, int k0, int k1)
{
    const struct vp_solve_part *p = sol->part;
    if (!p || !p->has_out) return -2;
    /* this rank's lowest plane in its own box (the boxes of all ranks tile the grid), then the
     * lowest over the ranks: a plane's flag summed */
    int lo[3], hi[3];
    const int nk = k1 - k0 + 1;
    double *hit = calloc((size_t)(nk > 0 ? nk : 1), sizeof *hit);
    if (vp_petsc_agree(hit ? VP_OK : vp_error_set(VP_ERR_MEM, "fields: out of memory"))) {
        free(hit);
        return -1;
    }
    if (vp_petsc_own_box(lo, hi)) memset(lo, 0, sizeof lo), memset(hi, 0, sizeof hi);
    const vp_grid *b = &p->out.grid;
    for (int k = lo[2] > k0 ? lo[2] : k0; p->out.labels && k < hi[2] && k <= k1; k++)
        for (int j = lo[1]; j < hi[1] && !hit[k - k0]; j++) {
            const uint16_t *row = p->out.labels + vp_grid_index(b, lo[0] - p->olo[0], j - p->olo[1], k - p->olo[2]);
            for (int i = 0; i < hi[0] - lo[0] && !hit[k - k0]; i++) hit[k - k0] = is[row[i]];
        }
    int kmin = -1;
    vp_petsc_sum(hit, (size_t)(nk > 0 ? nk : 0));
    for (int k = 0; k < nk && kmin < 0; k++)
        if (hit[k] > 0) kmin = k0 + k;
    free(hit);
    return kmin;
}

void vp_solve_part_free(struct vp_solve_part *p)
{
    if (!p) return;
    drop_box(p);
    vp_domain_free(&p->out), vp_labels_free(&p->out_read);
    vp_solve_part_whole_free(p);
    for (int a = 0; a < 3; a++) free(p->planes[a]);
    free(p);
}
