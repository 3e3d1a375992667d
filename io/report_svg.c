/* Grouped bar charts as inline SVG for `voxphantom report` (the study's Fig. 5.10: Jz_avg and
 * Jxy_avg per brain region, one bar per case): axes with a "nice" 1-2-5 tick step, a legend, and a
 * <title> on every bar so the exact value shows on hover. */
#include <math.h>

#include "vp_report.h"

static double nice_step(double range)
{
    if (!(range > 0)) return 1;
    double raw = range / 5, p = pow(10, floor(log10(raw)));
    double m = raw / p;
    return (m <= 1 ? 1 : m <= 2 ? 2 : m <= 5 ? 5 : 10) * p;
}

void vp_html_bar_chart(vp_html *h, const vp_bar_chart *c)
{
    int W = c->width > 0 ? c->width : 760, H = c->height > 0 ? c->height : 320;
    int left = 64, right = 150, top = 28, bottom = 64;
    double vmax = 0;
    for (int i = 0; i < c->n_groups * c->n_series; i++)
        if (isfinite(c->values[i]) && c->values[i] > vmax) vmax = c->values[i];
    double step = nice_step(vmax);
    double ymax = step * ceil(vmax / step);
    if (!(ymax > 0)) ymax = 1;
    double pw = W - left - right, ph = H - top - bottom;
    vp_html_printf(h, "<svg class=\"chart\" xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
                      "viewBox=\"0 0 %d %d\" font-family=\"sans-serif\" font-size=\"12\">\n", W, H, W, H);
    vp_html_printf(h, "<text x=\"%d\" y=\"16\" font-weight=\"bold\">", left);
    vp_html_text(h, c->title);
    vp_html_printf(h, "</text>\n");
    for (double y = 0; y <= ymax * (1 + 1e-9); y += step) {
        double py = top + ph * (1 - y / ymax);
        vp_html_printf(h, "<line x1=\"%d\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                          "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
                       left, left + pw, py, py, left - 4, py + 4, y);
    }
    vp_html_printf(h, "<text transform=\"translate(14,%.1f) rotate(-90)\" text-anchor=\"middle\">", top + ph / 2);
    vp_html_text(h, c->y_label);
    vp_html_printf(h, "</text>\n");
    double gw = pw / (c->n_groups > 0 ? c->n_groups : 1), bw = 0.8 * gw / (c->n_series > 0 ? c->n_series : 1);
    for (int g = 0; g < c->n_groups; g++) {
        double gx = left + g * gw + 0.1 * gw;
        for (int s = 0; s < c->n_series; s++) {
            double v = c->values[g * c->n_series + s];
            if (!isfinite(v)) continue;
            double bh = ph * fmax(v, 0) / ymax;
            vp_html_printf(h, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"%s\"><title>",
                           gx + s * bw, top + ph - bh, bw * 0.92, bh, c->colors[s]);
            vp_html_text(h, c->groups[g]);
            vp_html_printf(h, ", ");
            vp_html_text(h, c->series[s]);
            vp_html_printf(h, ": %.4g</title></rect>\n", v);
        }
        vp_html_printf(h, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\" transform=\"rotate(-30 %.1f %.1f)\">",
                       gx + 0.4 * gw, top + ph + 16, gx + 0.4 * gw, top + ph + 16);
        vp_html_text(h, c->groups[g]);
        vp_html_printf(h, "</text>\n");
    }
    vp_html_printf(h, "<line x1=\"%d\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#000\"/>\n", left, left + pw,
                   top + ph, top + ph);
    for (int s = 0; s < c->n_series; s++) {
        double ly = top + 8 + 18 * s;
        vp_html_printf(h, "<rect x=\"%.1f\" y=\"%.1f\" width=\"12\" height=\"12\" fill=\"%s\"/><text x=\"%.1f\" y=\"%.1f\">",
                       left + pw + 12, ly, c->colors[s], left + pw + 30, ly + 10);
        vp_html_text(h, c->series[s]);
        vp_html_printf(h, "</text>\n");
    }
    vp_html_printf(h, "</svg>\n");
}
