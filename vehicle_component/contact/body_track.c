/* Compiled twin of body_track.py's sphere_contacts / BodyTrackContact.wrench (Eq. B1) for one part: a sphere
 * against the ground plane z = -h_g and the two rail boxes [lo, hi] x [-h_g, 0] of the cross-section, in the
 * track frame of the part. The numpy functions are the reference (tests/test_vstep_body_track.py).
 *   prm [13]: h_g, k_ground, c_ground, mu_ground, k_rail, c_rail, mu_rail, v_reg, ramp, lo_left, hi_left,
 *             lo_right, hi_right
 * Returns the largest rail overlap (>= 0); F, M: total force and moment about the centre (track axes). */
#include <math.h>

static double clamp_bt(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* overlap p and outward normal (ny, nz) of the sphere (centre y, z, radius rad) against obstacle ob
 * (0 ground, 1 left rail, 2 right rail); body_track._obstacles */
static double obstacle(const double *prm, int ob, double y, double z, double rad, double *ny, double *nz) {
    const double h_g = prm[0];
    if (ob == 0) {
        *ny = 0.0; *nz = 1.0;
        return rad - (z + h_g);
    }
    {
        const double lo = prm[9 + 2 * (ob - 1)], hi = prm[10 + 2 * (ob - 1)];
        const double dy = y - clamp_bt(y, lo, hi), dz = z - clamp_bt(z, -h_g, 0.0), d = hypot(dy, dz);
        if (d > 0.0) {
            *ny = dy / d; *nz = dz / d;
            return rad - d;
        } else {        /* centre inside the box: out through the nearest face (first of equals, as argmin) */
            const double f0 = -z, f1 = y - lo, f2 = hi - y;
            if (f0 <= f1 && f0 <= f2) { *ny = 0.0; *nz = 1.0; return rad + f0; }
            if (f1 <= f2) { *ny = -1.0; *nz = 0.0; return rad + f1; }
            *ny = 1.0; *nz = 0.0;
            return rad + f2;
        }
    }
}

double dcw_sphere_wrench(const double *prm, const double *pos, const double *vel, double rad, double *F, double *M) {
    double ovl = 0.0;
    for (int q = 0; q < 3; q++) F[q] = M[q] = 0.0;
    for (int ob = 0; ob < 3; ob++) {
        double ny, nz, p = obstacle(prm, ob, pos[1], pos[2], rad, &ny, &nz);
        const int r = ob ? 1 : 0;
        if (ob && p > ovl) ovl = p;
        if (!(p > 0.0)) continue;
        {
            const double k = prm[1 + 3 * r], c = prm[2 + 3 * r], mu = prm[3 + 3 * r], v_reg = prm[7];
            const double vn = vel[1] * ny + vel[2] * nz;
            double N = k * p - c * vn * clamp_bt(p / prm[8], 0.0, 1.0);
            N = N > 0.0 ? N : 0.0;
            {
                const double tx = vel[0], ty = vel[1] - vn * ny, tz = vel[2] - vn * nz;
                const double fr = mu * N / sqrt(tx * tx + ty * ty + tz * tz + v_reg * v_reg);
                const double fx = -fr * tx, fy = -fr * ty + N * ny, fz = -fr * tz + N * nz;
                const double ay = -rad * ny, az = -rad * nz;      /* centre -> contact point (x: 0) */
                F[0] += fx; F[1] += fy; F[2] += fz;
                M[0] += ay * fz - az * fy; M[1] += az * fx; M[2] += -ay * fx;
            }
        }
    }
    return ovl;
}
