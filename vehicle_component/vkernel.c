/* Compiled right-hand side of the vehicle (same equations as model.py / suspension.py / wheelset_track.py /
 * track.py, which remain the reference implementation; tests/test_vehicle_kernel.py checks the agreement).
 * Loaded with ctypes by vkernel.py. No allocation, no global state: every array is passed in. */
#include <math.h>

#define NB 7
#define NWS 4

static const double G1 = 0.21132486540518711775;  /* 0.5 - 0.5/sqrt(3) */
static const double G2 = 0.78867513459481288225;  /* 0.5 + 0.5/sqrt(3) */

/* R from the sines and cosines of the three angles: sc = (sin, cos) of ang[0], ang[1], ang[2] */
static void rotation_sc(const double *sc, double *R) {
    double sps = sc[0], cps = sc[1], sph = sc[2], cph = sc[3], sth = sc[4], cth = sc[5];
    double a = sps * sph, b = cps * sph;
    R[0] = cps * cth - a * sth; R[1] = -sps * cph; R[2] = cps * sth + a * cth;
    R[3] = sps * cth + b * sth; R[4] = cps * cph; R[5] = sps * sth - b * cth;
    R[6] = -cph * sth;          R[7] = sph;       R[8] = cph * cth;
}

static void trig(const double *ang, double *sc) {
    for (int i = 0; i < 3; i++) {
        sc[2 * i] = sin(ang[i]);
        sc[2 * i + 1] = cos(ang[i]);
    }
}

static void rotation(const double *ang, double *R) {
    double sc[6];
    trig(ang, sc);
    rotation_sc(sc, R);
}

/* the same, for vstep.c */
void vk_rotation(const double *ang, double *R) { rotation(ang, R); }

/* the angle rates from the body rates w, with sc the sines and cosines of the angles (trig) */
static void angle_rates_sc(const double *sc, const double *w, double *out) {
    double s2 = sc[4], c2 = sc[5];
    double psid = (c2 * w[2] - s2 * w[0]) / sc[3];
    out[0] = psid;
    out[1] = c2 * w[0] + s2 * w[2];
    out[2] = w[1] - sc[2] * psid;
}

static void angle_rates(const double *ang, const double *w, double *out) {
    double sc[6];
    trig(ang, sc);
    angle_rates_sc(sc, w, out);
}

static void angles_from_matrix(const double *R, double *out) {
    double r21 = R[7];
    if (r21 > 1.0) r21 = 1.0;
    if (r21 < -1.0) r21 = -1.0;
    out[1] = asin(r21);
    out[0] = atan2(-R[1], R[4]);
    out[2] = atan2(-R[6], R[8]);
}

static void mv(const double *R, const double *x, double *y) {      /* y = R x */
    y[0] = R[0] * x[0] + R[1] * x[1] + R[2] * x[2];
    y[1] = R[3] * x[0] + R[4] * x[1] + R[5] * x[2];
    y[2] = R[6] * x[0] + R[7] * x[1] + R[8] * x[2];
}

static void mtv(const double *R, const double *x, double *y) {     /* y = R^T x */
    y[0] = R[0] * x[0] + R[3] * x[1] + R[6] * x[2];
    y[1] = R[1] * x[0] + R[4] * x[1] + R[7] * x[2];
    y[2] = R[2] * x[0] + R[5] * x[1] + R[8] * x[2];
}

static void cross(const double *a, const double *b, double *c) {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static double sgn(double x) { return (x > 0) - (x < 0); }

/* ---- track ------------------------------------------------------------------------------------------- */
/* trk: [s_grid0, ds, n, kappa_curve, phi_curve, s0, s1]; grid arrays psi, x, y, k, dk */
static double ramp(const double *trk, double s) {
    double s0 = trk[5], s1 = trk[6], r;
    if (s < 0.0) s = 0.0;
    if (s1 <= s0) return s >= s0 ? 1.0 : 0.0;
    r = (s - s0) / (s1 - s0);
    return r < 0.0 ? 0.0 : (r > 1.0 ? 1.0 : r);
}

static void centreline(const double *trk, const double *gpsi, const double *gx, const double *gy,
                       const double *gk, const double *gdk, double s, double *out) {
    long n = (long)trk[2];
    long i = (long)((s - trk[0]) / trk[1]);
    double d, k, dk, a1, a2, p1, p2;
    if (i < 0) i = 0;
    if (i > n - 2) i = n - 2;
    d = s - (trk[0] + trk[1] * (double)i);
    k = gk[i]; dk = gdk[i];
    a1 = G1 * d; a2 = G2 * d;
    p1 = gpsi[i] + k * a1 + 0.5 * dk * a1 * a1;
    p2 = gpsi[i] + k * a2 + 0.5 * dk * a2 * a2;
    out[0] = gx[i] + 0.5 * d * (cos(p1) + cos(p2));
    out[1] = gy[i] + 0.5 * d * (sin(p1) + sin(p2));
    out[2] = gpsi[i] + k * d + 0.5 * dk * d * d;
    out[3] = k + dk * d;
}

/* reference data at s (n wheelsets): ref rows x, y, psi, kappa, dkappa, phi, dphi, cos psi, sin psi */
void vk_reference(const double *trk, const double *gpsi, const double *gx, const double *gy, const double *gk,
                  const double *gdk, const double *s, int n, double *ref) {
    const double h = 1e-3;
    for (int k = 0; k < n; k++) {
        double c[4];
        centreline(trk, gpsi, gx, gy, gk, gdk, s[k], c);
        ref[0 * n + k] = c[0];
        ref[1 * n + k] = c[1];
        ref[2 * n + k] = c[2];
        ref[3 * n + k] = c[3];
        ref[4 * n + k] = trk[3] * (ramp(trk, s[k] + h) - ramp(trk, s[k] - h)) / (2 * h);
        ref[5 * n + k] = trk[4] * ramp(trk, s[k]);
        ref[6 * n + k] = trk[4] * (ramp(trk, s[k] + h) - ramp(trk, s[k] - h)) / (2 * h);
        ref[7 * n + k] = cos(c[2]);
        ref[8 * n + k] = sin(c[2]);
    }
}

/* one projection iteration per call for the wheelsets' centres in state y (bodies 3..6) */
void vk_project(const double *trk, const double *gpsi, const double *gx, const double *gy, const double *gk,
                const double *gdk, const double *y, double *s, int iterations) {
    for (int k = 0; k < NWS; k++) {
        const double *r = y + 3 * (3 + k);
        for (int it = 0; it < iterations; it++) {
            double c[4], cs, sn, ex, ey;
            centreline(trk, gpsi, gx, gy, gk, gdk, s[k], c);
            cs = cos(c[2]); sn = sin(c[2]);
            ex = r[0] - c[0]; ey = r[1] - c[1];
            s[k] += (ex * cs + ey * sn) / (1.0 - c[3] * (-ex * sn + ey * cs));
        }
    }
}

/* ---- wheelset kinematics relative to the track (contact input) ----------------------------------------- */
/* fields (11 x 4): y, z, roll, yaw, vx, vy, vz, roll_rate, yaw_rate, spin, curvature; T (4 x 9); s (4) */
void vk_kinematics(const double *y, const double *ref, double r0h, double *fields, double *Tout, double *sout) {
    const int n = NWS;
    for (int k = 0; k < n; k++) {
        int b = 3 + k;
        const double *r = y + 3 * b, *ang = y + 21 + 3 * b, *v = y + 42 + 3 * b, *w = y + 63 + 3 * b;
        double R[9], wg[3], T[9], e[3], pos[3], vt[3], Rrel[9], a[3], wr[3], wrb[3], rates[3];
        double x0 = ref[0 * n + k], y0 = ref[1 * n + k], psi0 = ref[2 * n + k], k0 = ref[3 * n + k];
        double dk = ref[4 * n + k], phi0 = ref[5 * n + k], dphi = ref[6 * n + k];
        double c0 = ref[7 * n + k], s0 = ref[8 * n + k];
        double ex, ey, along, lat, delta, kd, psi, kappa, phi, half, cx, cy, sps, cps, sph, cph, lat_h, sdot;
        rotation(ang, R);
        mv(R, w, wg);
        ex = r[0] - x0; ey = r[1] - y0;
        along = ex * c0 + ey * s0;
        lat = ey * c0 - ex * s0;
        delta = along / (1.0 - k0 * lat);
        kd = k0 * delta;
        psi = psi0 + kd + 0.5 * dk * delta * delta;
        kappa = k0 + dk * delta;
        phi = phi0 + dphi * delta;
        half = 0.5 * kd * delta;
        cx = x0 + delta * c0 - half * s0;
        cy = y0 + delta * s0 + half * c0;
        sps = sin(psi); cps = cos(psi); sph = sin(phi); cph = cos(phi);
        T[0] = cps; T[1] = -sps * cph; T[2] = sps * sph;
        T[3] = sps; T[4] = cps * cph;  T[5] = -cps * sph;
        T[6] = 0.0; T[7] = sph;        T[8] = cph;
        e[0] = r[0] - cx; e[1] = r[1] - cy; e[2] = r[2];
        mtv(T, e, pos);
        mtv(T, v, vt);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                Rrel[3 * i + j] = T[i] * R[j] + T[3 + i] * R[3 + j] + T[6 + i] * R[6 + j];
        angles_from_matrix(Rrel, a);
        lat_h = e[1] * cps - e[0] * sps;
        sdot = (v[0] * cps + v[1] * sps) / (1.0 - kappa * lat_h);
        wr[0] = wg[0] - dphi * cps * sdot;
        wr[1] = wg[1] - dphi * sps * sdot;
        wr[2] = wg[2] - kappa * sdot;
        mtv(R, wr, wrb);
        angle_rates(a, wrb, rates);
        fields[0 * n + k] = pos[1];
        fields[1 * n + k] = pos[2] - r0h;
        fields[2 * n + k] = a[1];
        fields[3 * n + k] = a[0];
        fields[4 * n + k] = vt[0];
        fields[5 * n + k] = vt[1];
        fields[6 * n + k] = vt[2];
        fields[7 * n + k] = rates[1];
        fields[8 * n + k] = rates[0];
        fields[9 * n + k] = rates[2];
        fields[10 * n + k] = kappa;
        for (int i = 0; i < 9; i++) Tout[9 * k + i] = T[i];
        sout[k] = delta;   /* arc-length change; the caller adds the reference s */
    }
}

/* ---- right-hand side ---------------------------------------------------------------------------------- */
typedef struct {
    const double *mass, *J; double gravity; const int *fixed;
    int E; const int *bi, *bj; const double *si, *sj, *kk, *cc, *pre, *gap, *kb, *d0, *krot, *crot;
    const int *has_rot; const int *uni; const double *unip;
    int nt; const int *te, *ta, *tkind, *toff, *tn; const double *tx, *tf;
    int ncp; const int *cpb; const double *cpl;
    const double *trk, *gpsi, *gx, *gy, *gk, *gdk;
} vk_model;

void vk_rhs(double t, const double *y, double traction,
            const double *mass, const double *J, double gravity, const int *fixed,
            int E, const int *bi, const int *bj, const double *si, const double *sj, const double *kk,
            const double *cc, const double *pre, const double *gap, const double *kb, const double *d0,
            const double *fail, const double *krot, const double *crot, const int *has_rot,
            const int *uni, const double *unip,
            int nt, const int *te, const int *ta, const int *tkind, const int *toff, const int *tn,
            const double *tx, const double *tf,
            int ncp, const int *cpb, const double *cpl, const double *cpF, int cp_active,
            int use_contact, const double *cF, const double *cM, const double *Tc,
            double *out);

/* the same with the constant model data in one struct (fewer ctypes arguments per call) */
void vk_rhs_m(const vk_model *m, double t, const double *y, double traction, const double *fail,
              const double *cpF, int cp_active, int use_contact, const double *cF, const double *cM,
              const double *Tc, double *out) {
    vk_rhs(t, y, traction, m->mass, m->J, m->gravity, m->fixed, m->E, m->bi, m->bj, m->si, m->sj, m->kk, m->cc,
           m->pre, m->gap, m->kb, m->d0, fail, m->krot, m->crot, m->has_rot, m->uni, m->unip, m->nt, m->te, m->ta, m->tkind,
           m->toff, m->tn, m->tx, m->tf, m->ncp, m->cpb, m->cpl, cpF, cp_active, use_contact, cF, cM, Tc, out);
}

/* RK4 stage state: ys = y + a * k (84) */
void vk_axpy(const double *y, double a, const double *k, double *ys) {
    for (int i = 0; i < 84; i++) ys[i] = y[i] + a * k[i];
}

/* RK4 combination: y_new = y + h/6 (k1 + 2 k2 + 2 k3 + k4) */
void vk_rk4_combine(const double *y, double h, const double *k1, const double *k2, const double *k3,
                    const double *k4, double *ynew) {
    double c = h / 6.0;
    for (int i = 0; i < 84; i++) ynew[i] = y[i] + c * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}
/* bodies: mass[7], J[21], gravity, fixed[7];
 * elements (E): bi, bj, si, sj, k, c, pre, gap, kb, d0, fail, krot, crot, has_rot (E ints),
 *   uni (E ints: unilateral contact with friction), unip (E x 11: 6 face gaps +x,-x,+y,-y,+z,-z, k_n, c_n, mu, v_reg, rho);
 * tables (nt): te, ta, tkind, toff, tn, tx, tf (extended tables);
 * cps (16): cpb, cpl, cpF, cp_active; contact: use_contact, cF (4x3), cM (4x3), T (4x9) */
void vk_rhs(double t, const double *y, double traction,
            const double *mass, const double *J, double gravity, const int *fixed,
            int E, const int *bi, const int *bj, const double *si, const double *sj, const double *kk,
            const double *cc, const double *pre, const double *gap, const double *kb, const double *d0,
            const double *fail, const double *krot, const double *crot, const int *has_rot,
            const int *uni, const double *unip,
            int nt, const int *te, const int *ta, const int *tkind, const int *toff, const int *tn,
            const double *tx, const double *tf,
            int ncp, const int *cpb, const double *cpl, const double *cpF, int cp_active,
            int use_contact, const double *cF, const double *cM, const double *Tc,
            double *out) {
    double R[NB][9], wg[NB][3], force[NB][3], torque[NB][3], sc[NB][6];
    const double *r = y, *ang = y + 21, *v = y + 42, *w = y + 63;
    for (int b = 0; b < NB; b++) {
        trig(ang + 3 * b, sc[b]);            /* sin and cos of each angle once: R and the angle rates */
        rotation_sc(sc[b], R[b]);
        mv(R[b], w + 3 * b, wg[b]);
        force[b][0] = force[b][1] = 0.0;
        force[b][2] = -mass[b] * gravity;
        torque[b][0] = torque[b][1] = torque[b][2] = 0.0;
    }
    for (int e = 0; e < E; e++) {
        int i = bi[e], j = bj[e];
        const double *Ri = R[i];
        double rsi[3], rsj[3], pj[3], armi[3], u[3], d[3], dd[3], vrel[3], c1[3], c2[3], f[3], F[3], m1[3], m2[3];
        double tu[3] = {0.0, 0.0, 0.0};
        int alive = t < fail[e];
        mv(Ri, si + 3 * e, rsi);
        mv(R[j], sj + 3 * e, rsj);
        for (int a = 0; a < 3; a++) {
            pj[a] = r[3 * j + a] + rsj[a];
            armi[a] = pj[a] - r[3 * i + a];
            u[a] = armi[a] - rsi[a];
        }
        cross(wg[j], rsj, c1);
        cross(wg[i], armi, c2);
        for (int a = 0; a < 3; a++) vrel[a] = (v[3 * j + a] + c1[a]) - (v[3 * i + a] + c2[a]);
        mtv(Ri, u, d);
        mtv(Ri, vrel, dd);
        for (int a = 0; a < 3; a++) {
            int q = 3 * e + a;
            d[a] -= d0[q];
            f[a] = pre[q] - kk[q] * d[a] - cc[q] * dd[a];
            if (kb[q] > 0.0) {
                double ex = fabs(d[a]) - gap[q];
                if (ex > 0.0) f[a] -= kb[q] * sgn(d[a]) * ex;
            }
        }
        for (int q = 0; q < nt; q++) {
            if (te[q] != e) continue;
            {
                double x = tkind[q] ? dd[ta[q]] : d[ta[q]];
                const double *xs = tx + toff[q], *fs = tf + toff[q];
                int n = tn[q], m = 0;
                double val;
                if (x <= xs[0]) val = fs[0];
                else if (x >= xs[n - 1]) val = fs[n - 1];
                else {
                    while (m < n - 2 && x > xs[m + 1]) m++;
                    val = fs[m] + (fs[m + 1] - fs[m]) * (x - xs[m]) / (xs[m + 1] - xs[m]);
                }
                f[ta[q]] -= val;
            }
        }
        if (uni[e]) {   /* unilateral faces (+x,-x,+y,-y,+z,-z) with regularised Coulomb friction at p_c */
            const double *p = unip + 11 * e;
            double dw[3], wl[3];
            for (int a = 0; a < 3; a++) { dw[a] = wg[j][a] - wg[i][a]; f[a] = 0.0; tu[a] = 0.0; }
            mtv(Ri, dw, wl);
            for (int q = 0; q < 6; q++) {
                int a = q >> 1;
                double s = (q & 1) ? -1.0 : 1.0, g = s * d[a] - p[q], N, del[3] = {0.0, 0.0, 0.0}, uu[3], ff[3];
                double sc, m4[3];
                if (!(g > 0.0)) continue;
                N = p[6] * g + p[7] * s * dd[a];
                if (N < 0.0) N = 0.0;
                del[a] = s * p[10];
                cross(wl, del, uu);
                for (int b = 0; b < 3; b++) uu[b] += dd[b];
                uu[a] = 0.0;
                sc = p[8] * N / sqrt(uu[0] * uu[0] + uu[1] * uu[1] + uu[2] * uu[2] + p[9] * p[9]);
                for (int b = 0; b < 3; b++) ff[b] = -sc * uu[b];
                ff[a] -= s * N;
                cross(del, ff, m4);
                for (int b = 0; b < 3; b++) { f[b] += ff[b]; tu[b] += m4[b]; }
            }
        }
        if (!alive) f[0] = f[1] = f[2] = 0.0;
        mv(Ri, f, F);
        cross(rsj, F, m1);
        cross(armi, F, m2);
        for (int a = 0; a < 3; a++) {
            force[j][a] += F[a];
            force[i][a] -= F[a];
            torque[j][a] += m1[a];
            torque[i][a] -= m2[a];
        }
        if (uni[e] && alive) {   /* the face forces act at p_c = p_j + R_i rho n */
            double m3[3];
            mv(Ri, tu, m3);
            for (int a = 0; a < 3; a++) {
                torque[j][a] += m3[a];
                torque[i][a] -= m3[a];
            }
        }
        if (has_rot[e] && alive) {
            double col[3] = {R[j][1], R[j][4], R[j][7]}, av[3], dw[3], wrel[3], gx[3], gz[3], ti[3], tg[3];
            double rho2, rho, thx, thz, thdx, thdz, mx, mz;
            mtv(Ri, col, av);
            rho2 = av[0] * av[0] + av[1] * av[1];
            rho = sqrt(rho2);
            thx = atan2(av[2], rho);
            thz = atan2(-av[0], av[1]);
            gx[0] = av[1] / rho; gx[1] = -av[0] / rho; gx[2] = 0.0;
            gz[0] = -av[2] * av[0] / rho2; gz[1] = -av[2] * av[1] / rho2; gz[2] = 1.0;
            for (int a = 0; a < 3; a++) dw[a] = wg[j][a] - wg[i][a];
            mtv(Ri, dw, wrel);
            thdx = gx[0] * wrel[0] + gx[1] * wrel[1] + gx[2] * wrel[2];
            thdz = gz[0] * wrel[0] + gz[1] * wrel[1] + gz[2] * wrel[2];
            mx = -(krot[2 * e] * thx + crot[2 * e] * thdx);
            mz = -(krot[2 * e + 1] * thz + crot[2 * e + 1] * thdz);
            for (int a = 0; a < 3; a++) ti[a] = mx * gx[a] + mz * gz[a];
            mv(Ri, ti, tg);
            for (int a = 0; a < 3; a++) {
                torque[j][a] += tg[a];
                torque[i][a] -= tg[a];
            }
        }
    }
    if (traction != 0.0)
        for (int a = 0; a < 3; a++) force[0][a] += traction * R[0][3 * a];
    if (cp_active)
        for (int p = 0; p < ncp; p++) {
            int b = cpb[p];
            double arm[3], m[3];
            mv(R[b], cpl + 3 * p, arm);
            cross(arm, cpF + 3 * p, m);
            for (int a = 0; a < 3; a++) {
                force[b][a] += cpF[3 * p + a];
                torque[b][a] += m[a];
            }
        }
    if (use_contact)
        for (int k = 0; k < NWS; k++) {
            double Fg[3], Mg[3];
            mv(Tc + 9 * k, cF + 3 * k, Fg);
            mv(Tc + 9 * k, cM + 3 * k, Mg);
            for (int a = 0; a < 3; a++) {
                force[3 + k][a] += Fg[a];
                torque[3 + k][a] += Mg[a];
            }
        }
    for (int b = 0; b < NB; b++) {
        const double *wb = w + 3 * b, *Jb = J + 3 * b;
        double taub[3], Jw[3], gyro[3], angd[3];
        mtv(R[b], torque[b], taub);
        for (int a = 0; a < 3; a++) Jw[a] = Jb[a] * wb[a];
        cross(wb, Jw, gyro);
        angle_rates_sc(sc[b], wb, angd);
        for (int a = 0; a < 3; a++) {
            if (fixed[b]) {
                out[3 * b + a] = 0.0;
                out[21 + 3 * b + a] = 0.0;
                out[42 + 3 * b + a] = 0.0;
                out[63 + 3 * b + a] = 0.0;
            } else {
                out[3 * b + a] = v[3 * b + a];
                out[21 + 3 * b + a] = angd[a];
                out[42 + 3 * b + a] = force[b][a] / mass[b];
                out[63 + 3 * b + a] = (taub[a] - gyro[a]) / Jb[a];
            }
        }
    }
}

/* after an internal step: one projection iteration of the wheelset arc lengths, then the track reference
 * for the next step (the model struct carries the track grid) */
void vk_track_update(const vk_model *m, const double *y, double *s, double *ref) {
    vk_project(m->trk, m->gpsi, m->gx, m->gy, m->gk, m->gdk, y, s, 1);
    vk_reference(m->trk, m->gpsi, m->gx, m->gy, m->gk, m->gdk, s, NWS, ref);
}

/* the track frame of a point p: *s projected `iterations` times from its guess (Track.project, in place), then
 * the origin (3, on the centreline at z = 0) and T (9, track -> global) there (Track.frames) */
void vk_track_frame(const vk_model *m, const double *p, double *s, int iterations, double *origin, double *T) {
    double c[4], cps, sps, cph, sph, phi;
    for (int it = 0; it < iterations; it++) {
        double cs, sn, ex, ey;
        centreline(m->trk, m->gpsi, m->gx, m->gy, m->gk, m->gdk, *s, c);
        cs = cos(c[2]); sn = sin(c[2]);
        ex = p[0] - c[0]; ey = p[1] - c[1];
        *s = *s + (ex * cs + ey * sn) / (1.0 - c[3] * (-ex * sn + ey * cs));
    }
    centreline(m->trk, m->gpsi, m->gx, m->gy, m->gk, m->gdk, *s, c);
    phi = m->trk[4] * ramp(m->trk, *s);
    cps = cos(c[2]); sps = sin(c[2]); cph = cos(phi); sph = sin(phi);
    T[0] = cps; T[1] = -sps * cph; T[2] = sps * sph;
    T[3] = sps; T[4] = cps * cph;  T[5] = -cps * sph;
    T[6] = 0.0; T[7] = sph;        T[8] = cph;
    origin[0] = c[0]; origin[1] = c[1]; origin[2] = 0.0;
}

/* k[42:84] += the accelerations of global forces and torques (7 x 3, about the centres) on the free bodies:
 * force / m and J^-1 R^T torque (VehicleModel._body_track_add_derivative) */
void vk_add_wrench_rates(const vk_model *m, const double *y, const double *force, const double *torque,
                         double *k) {
    for (int b = 0; b < NB; b++) {
        double R[9], tb[3];
        if (m->fixed[b]) continue;
        rotation(y + 21 + 3 * b, R);
        mtv(R, torque + 3 * b, tb);
        for (int a = 0; a < 3; a++) {
            k[42 + 3 * b + a] += force[3 * b + a] * (1.0 / m->mass[b]);
            k[63 + 3 * b + a] += tb[a] * (1.0 / m->J[3 * b + a]);
        }
    }
}

/* track-relative offsets of the 7 bodies (VehicleModel.body_track_offsets): arc length s (in place, projected
 * `iterations` times from the guess), lateral y and vertical z in the track frame, yaw relative to it;
 * out (4 x 7) rows s, y, z, yaw */
void vk_body_offsets(const vk_model *m, const double *y, double *s, int iterations, double *out) {
    for (int b = 0; b < NB; b++) {
        const double *r = y + 3 * b;
        double o[3], R[9], T[9], e[3], pos[3], M[9], a[3];
        vk_track_frame(m, r, s + b, iterations, o, T);
        e[0] = r[0] - o[0]; e[1] = r[1] - o[1]; e[2] = r[2];
        mtv(T, e, pos);
        rotation(y + 21 + 3 * b, R);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                M[3 * i + j] = T[i] * R[j] + T[3 + i] * R[3 + j] + T[6 + i] * R[6 + j];
        angles_from_matrix(M, a);
        out[b] = s[b];
        out[NB + b] = pos[1];
        out[2 * NB + b] = pos[2];
        out[3 * NB + b] = a[0];
    }
}

/* outputs of VehicleModel.output_array that need the bodies' rotations: out[0..1] the yaw of bogies 1 and 2
 * relative to the carbody (bogie_yaw_rel_carbody_rad: the first Tait-Bryan angle of R_0^T R_b), out[2] the
 * largest overlap of rigid parts beyond the laws' own travel (ForceElements.overlap_m) over the nc counted
 * elements cnt not failed at t: |d_a| - clearance of a stop (stop[3e + a]), s d_a - gap of a face
 * (unilateral elements), less allow[e]; 0 when none overlaps */
void vk_output_extras(const vk_model *m, double t, const double *y, const double *fail, int nc, const int *cnt,
                      const double *allow, const int *stop, double *out) {
    double R[NB][9], best = 0.0;
    const double *r = y;
    for (int b = 0; b < NB; b++) rotation(y + 21 + 3 * b, R[b]);
    for (int q = 0; q < 2; q++) {
        const double *A = R[0], *B = R[q + 1];
        double m01 = A[0] * B[1] + A[3] * B[4] + A[6] * B[7], m11 = A[1] * B[1] + A[4] * B[4] + A[7] * B[7];
        out[q] = atan2(-m01, m11);
    }
    for (int k = 0; k < nc; k++) {
        int e = cnt[k], i = m->bi[e], j = m->bj[e];
        double rsi[3], rsj[3], u[3], d[3], pen = -INFINITY;
        if (!(t < fail[e])) continue;
        mv(R[i], m->si + 3 * e, rsi);
        mv(R[j], m->sj + 3 * e, rsj);
        for (int a = 0; a < 3; a++) u[a] = ((r[3 * j + a] + rsj[a]) - r[3 * i + a]) - rsi[a];
        mtv(R[i], u, d);
        for (int a = 0; a < 3; a++) d[a] -= m->d0[3 * e + a];
        if (m->uni[e]) {
            for (int f = 0; f < 6; f++) {
                double g = ((f & 1) ? -1.0 : 1.0) * d[f >> 1] - m->unip[11 * e + f];
                if (g > pen) pen = g;
            }
        } else {
            for (int a = 0; a < 3; a++)
                if (stop[3 * e + a] && fabs(d[a]) - m->gap[3 * e + a] > pen) pen = fabs(d[a]) - m->gap[3 * e + a];
        }
        if (pen - allow[e] > best) best = pen - allow[e];
    }
    out[2] = best;
}
