/* Tissue dielectric properties from the 4-term Cole-Cole model of Gabriel, Lau & Gabriel (1996),
 * Phys. Med. Biol. 41, 2271-2293, with the parameters shipped in data/gabriel1996.tsv:
 *   eps(w) = ef + sum_n del_n / (1 + (j w tau_n)^(1 - alf_n)) + sig / (j w eps0)
 *   eps_r = Re eps,  sigma = -Im(eps) w eps0  (S/m, ionic and dielectric loss together).
 * Valid from 10 Hz to 100 GHz; outside that range evaluation fails. Tissue names match ignoring
 * case, spaces, '_' and '-' ("BrainGreyMatter" == "brain_grey_matter"), or by a listed alias. */
#ifndef VP_DIELECTRIC_H
#define VP_DIELECTRIC_H

#include "vp_api.h"

#include "vp_error.h"
#include "vp_tissue.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VP_DIELECTRIC_FMIN_HZ 10.0
#define VP_DIELECTRIC_FMAX_HZ 100e9
#define VP_EPS0 8.8541878128e-12 /* F/m */

typedef struct {
    char name[VP_NAME_MAX];
    char aliases[4 * VP_NAME_MAX]; /* comma-separated, "" when none */
    double ef;                     /* eps_inf */
    double del[4];                 /* dispersion magnitudes */
    double tau[4];                 /* relaxation times, s */
    double alf[4];                 /* Cole-Cole broadening, 0..1 */
    double sig;                    /* ionic conductivity, S/m */
} vp_dielectric_params;

typedef struct {
    vp_dielectric_params *rows;
    int n;
} vp_dielectric_table;

/* Loads a parameter table (TSV, header "name ef del1 tau1 alf1 ... del4 tau4 alf4 sig [aliases]",
 * '#' comment lines). path NULL loads the shipped data/gabriel1996.tsv. */
VP_API vp_status vp_dielectric_load(const char *path, vp_dielectric_table *t);
VP_API void vp_dielectric_free(vp_dielectric_table *t);

/* Row of a tissue name or alias (normalised as above); NULL when absent. */
VP_API const vp_dielectric_params *vp_dielectric_find(const vp_dielectric_table *t, const char *name);

/* Fails (VP_ERR_ARG) unless freq_hz is finite and within 10 Hz..100 GHz. */
VP_API vp_status vp_dielectric_check_freq(double freq_hz);

/* Relative permittivity and conductivity (S/m) at freq_hz. Either output may be NULL. */
VP_API vp_status vp_dielectric_eval(const vp_dielectric_params *p, double freq_hz, double *eps_r,
                             double *sigma_S_per_m);

/* Properties of every row of a tissue table, through its `gabriel` column: eps_r[i], sigma[i]
 * for tissues->rows[i] (either array may be NULL). A row with an empty or unknown gabriel name
 * fails naming the tissue. */
VP_API vp_status vp_dielectric_for_tissues(const vp_dielectric_table *d, const vp_tissue_table *tissues,
                                    double freq_hz, double *eps_r, double *sigma_S_per_m);

/* Loads the shipped table and overwrites every row's `sigma` with its Gabriel conductivity at
 * freq_hz (what `solve --sigma-from gabriel:1kHz` needs). Nothing changes on failure. */
VP_API vp_status vp_dielectric_set_sigma(vp_tissue_table *tissues, double freq_hz);

#ifdef __cplusplus
}
#endif
#endif
