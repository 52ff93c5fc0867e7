/* A batch of plain contacts (contact_batch.h). The body of the loop is pair_touch (forces.c)
 * and the contact law (contact.h) for one lane, with each branch written as both sides and a
 * selection: the lanes of a vector take different sides. A side a lane does not take may
 * divide by zero or take the root of a negative number; its value is never selected. The
 * selections are of doubles by doubles' comparisons (an int among them keeps the loop scalar
 * for SSE2), and the file is built with -fno-trapping-math, which lets the compiler compute
 * both sides (src/CMakeLists.txt); it changes no result. */
#include "engine/contact_batch.h"

#include <float.h>
#include <math.h>

#include "engine/simd.h"

CRATER_SIMD_CLONES void crater_contact_batch_run(crater_contact_batch *b, int count, const crater_contact_law *law,
                                           double dt) {
  const double k_load = law->k_load, k_unload = law->k_unload, one_rh = 1.0 - law->rh;
  const double hysteresis_scale = 0.5 * law->k_load * (1.0 - law->rh);
  const double k_shear = law->k_shear, mu = law->friction;
  const double hcs = law->half_compliance_shear, hcu = law->half_compliance_unload;
#pragma omp simd
  for (int j = 0; j < count; j++) {
    /* the history's size and its inverse (crater_history_mag2, crater_history_inverse) */
    const double h0 = b->shear[0][j], h1 = b->shear[1][j], h2 = b->shear[2][j];
    const double mag2 = h0 * h0 + h1 * h1 + h2 * h2;
    const double inv_mag2 = 1.0 / (mag2 >= DBL_MIN ? mag2 : 1.0);
    const double ra = b->ra[j], rb = b->rb[j], reach = ra + rb;
    const double dist = sqrt(b->dist2[j]), inv = 1.0 / dist;
    const double n0 = b->d[0][j] * inv, n1 = b->d[1][j] * inv, n2 = b->d[2][j] * inv;
    const double overlap = reach - dist;
    /* the contact point's relative velocity */
    const double s = dist / reach, sa = s * ra, sb = s * rb;
    const double ws0 = sa * b->wa[0][j] + sb * b->wb[0][j], ws1 = sa * b->wa[1][j] + sb * b->wb[1][j],
                 ws2 = sa * b->wa[2][j] + sb * b->wb[2][j];
    const double v0 = b->dv[0][j] - (ws1 * n2 - ws2 * n1), v1 = b->dv[1][j] - (ws2 * n0 - ws0 * n2),
                 v2 = b->dv[2][j] - (ws0 * n1 - ws1 * n0);
    /* the normal force (crater_normal_force) */
    const double d0 = b->dmax[j];
    const double unloading = k_unload * (overlap - d0 * one_rh);
    const double loaded = k_load * overlap, unloaded = unloading > 0.0 ? unloading : 0.0;
    const double fn = overlap > d0 ? loaded : unloaded;
    const double grown = hysteresis_scale * (overlap * overlap - d0 * d0);
    const double hysteresis = overlap > d0 ? grown : 0.0;
    /* the shear force (crater_tangential_force_from): last step's, turned into the plane */
    const double sn = h0 * n0 + h1 * n1 + h2 * n2, sn2 = sn * sn;
    double o0 = h0 - sn * n0, o1 = h1 - sn * n1, o2 = h2 - sn * n2;
    const double after = o0 * o0 + o1 * o1 + o2 * o2;
    const double turn_small = 1.0 + 0.5 * (sn2 * inv_mag2), turn_large = sqrt(mag2 / after);
    const double turn = sn2 < 1e-8 * mag2 ? turn_small : sn2 > 0.0 ? (after > 0.0 ? turn_large : 1.0) : 1.0;
    /* (times 1 is exact, as not scaling is) */
    o0 *= turn, o1 *= turn, o2 *= turn;
    const double vn = v0 * n0 + v1 * n1 + v2 * n2;
    const double du0 = (v0 - vn * n0) * dt, du1 = (v1 - vn * n1) * dt, du2 = (v2 - vn * n2) * dt;
    double t0 = o0 + k_shear * du0, t1 = o1 + k_shear * du1, t2 = o2 + k_shear * du2;
    const double t2_stick = t0 * t0 + t1 * t1 + t2 * t2, cap = mu * fn;
    const double cap2 = cap * cap;
    const double to_cap = cap / sqrt(t2_stick);
    const double slide = t2_stick > cap2 ? (t2_stick > 0.0 ? to_cap : 0.0) : 1.0;
    t0 *= slide, t1 *= slide, t2 *= slide;
    const double t2_slide = t0 * t0 + t1 * t1 + t2 * t2, old2 = o0 * o0 + o1 * o1 + o2 * o2;
    const double work = 0.5 * ((o0 + t0) * du0 + (o1 + t1) * du1 + (o2 + t2) * du2);
    const double slip = t2_stick > cap2 ? work - (t2_slide - old2) * hcs : 0.0;
    const double tangential = (t2_stick > cap2 ? t2_slide : t2_stick) * hcs;
    /* the contact's outputs (crater_contact_force_from, pair_touch) */
    const double f0 = t0 - fn * n0, f1 = t1 - fn * n1, f2 = t2 - fn * n2;
    const double m0 = s * n0, m1 = s * n1, m2 = s * n2;
    b->f[0][j] = f0, b->f[1][j] = f1, b->f[2][j] = f2;
    b->m[0][j] = m1 * f2 - m2 * f1, b->m[1][j] = m2 * f0 - m0 * f2, b->m[2][j] = m0 * f1 - m1 * f0;
    b->elastic[j] = fn * fn * hcu + tangential;
    b->hysteresis[j] = hysteresis, b->friction[j] = slip, b->on[j] = overlap <= 0.0 ? 0.0 : 1.0;
    /* the history: ended where the overlap is not positive */
    b->shear[0][j] = overlap <= 0.0 ? 0.0 : t0;
    b->shear[1][j] = overlap <= 0.0 ? 0.0 : t1;
    b->shear[2][j] = overlap <= 0.0 ? 0.0 : t2;
    b->dmax[j] = overlap <= 0.0 ? 0.0 : overlap > d0 ? overlap : d0;
  }
}
