/* The head options shared by solve, sweep and leadfield (cli/vp_head_opts.h). */
#include "vp_head_opts.h"

#include "vp_head.h"

vp_status vp_cli_head_apply(const vp_opts *o, vp_labels *v, const char *labels_path)
{
    vp_head_opts h = {vp_opts_get(o, "landmarks"), vp_opts_get(o, "positions"), vp_opts_get(o, "regions"),
                      vp_opts_get(o, "region-table")};
    return vp_head_apply(v, labels_path, &h);
}
