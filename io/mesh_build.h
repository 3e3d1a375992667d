/* Internal to io/mesh_*.c: a growable mesh the readers append to, and small text helpers. */
#ifndef VP_MESH_BUILD_H
#define VP_MESH_BUILD_H

#include <stdio.h>

#include "vp_mesh.h"

typedef struct {
    vp_mesh m;
    int32_t cap_p, cap_t;
    int any_tissue;
} vp_mesh_build;

void vp_mb_init(vp_mesh_build *b);
vp_status vp_mb_node(vp_mesh_build *b, double x, double y, double z);
/* vp_mb_node after a check that names the element when a coordinate is NaN or Inf:
 * "PATH: KIND N has a non-finite coordinate (NaN or Inf)", e.g. kind "facet", "vertex", "line". */
vp_status vp_mb_node_of(vp_mesh_build *b, const double x[3], const char *path, const char *kind, long n);
/* An index read as a number: 1 and *out set when v is a whole number in [0, n); n <= INT32_MAX. */
int vp_mb_index(double v, long n, int32_t *out);
vp_status vp_mb_face(vp_mesh_build *b, int32_t a, int32_t c, int32_t d, uint16_t tissue);
/* Moves the result into m (trimming, dropping tissue ids when all faces have none). */
void vp_mb_finish(vp_mesh_build *b, vp_mesh *m);
void vp_mb_free(vp_mesh_build *b);

/* Whole file into memory (NUL-terminated); *len receives its size. */
vp_status vp_read_file(const char *path, char **buf, size_t *len);
/* Base name of a path without its extension, into out[64]. */
void vp_path_stem(const char *path, char *out);

/* Per-format readers and writers (io/mesh_*.c). */
vp_status vp_mesh_read_stl(const char *path, vp_mesh *m);
vp_status vp_mesh_read_nastran(const char *path, vp_mesh *m);
vp_status vp_mesh_read_obj(const char *path, vp_mesh *m);
vp_status vp_mesh_read_ply(const char *path, vp_mesh *m);
vp_status vp_mesh_read_off(const char *path, vp_mesh *m);
vp_status vp_mesh_read_asc(const char *path, vp_mesh *m);
vp_status vp_mesh_put_stl(FILE *fp, const vp_mesh *ms, int n, int ascii);
vp_status vp_mesh_put_nastran(FILE *fp, const vp_mesh *ms, int n, int field, int decimals, const char *path);
vp_status vp_mesh_put_obj(FILE *fp, const vp_mesh *ms, int n);
/* "x y z" lines of every node of the n meshes in order, full double precision (PLY and OFF). */
void vp_mesh_put_ascii_nodes(FILE *fp, const vp_mesh *ms, int n);
vp_status vp_mesh_put_ply(FILE *fp, const vp_mesh *ms, int n);
vp_status vp_mesh_put_off(FILE *fp, const vp_mesh *ms, int n);

#endif
