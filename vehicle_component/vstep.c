/* Whole RK4 internal steps of the vehicle in one call (the loop that vkernel.py's rk4_step drives from
 * Python, stage by stage, over the same functions): per stage the wheelset kinematics relative to the track
 * (vk_kinematics), the wheel-rail contact (dcw_contact_eval, contact/kernel.c), the right-hand side
 * (vk_rhs_m) and the stage state (vk_axpy); per step the RK4 combination, the projection of the wheelset arc
 * lengths and the next step's track reference (vk_track_update); after the last step the control-point
 * kinematics. The bogie-frame parts against the rails and the ground (contact/body_track.c, Eq. B1) are added
 * to a stage derivative when they are engaged (some wheel deeper than the gate and a frame point lower than
 * the rail-top bound, VehicleModel._body_track_engaged); the Python-driven path calls the same function
 * (vs_body_track). Same operations in the same order as the Python-driven path, so the results are
 * bit-identical (tests/test_vstep.py).
 *
 * vs_outputs: VehicleModel.output_array on flat ground in one call over the same functions.
 *
 * A step with non-finite contact inputs is not committed: the call returns the number of steps done and the
 * caller runs the rest on the Python-driven path (which raises the contact's clear error). */
#include <math.h>

#define NB 7
#define NWS 4
#define NY 84

typedef struct vk_model vk_model;     /* vkernel.c */
void vk_rhs_m(const vk_model *m, double t, const double *y, double traction, const double *fail,
              const double *cpF, int cp_active, int use_contact, const double *cF, const double *cM,
              const double *Tc, double *out);
void vk_axpy(const double *y, double a, const double *k, double *ys);
void vk_rk4_combine(const double *y, double h, const double *k1, const double *k2, const double *k3,
                    const double *k4, double *ynew);
void vk_kinematics(const double *y, const double *ref, double r0h, double *fields, double *Tout, double *sout);
void vk_track_update(const vk_model *m, const double *y, double *s, double *ref);
void vk_rotation(const double *ang, double *R);       /* as rotations.rotation_matrices */
void vk_track_frame(const vk_model *m, const double *p, double *s, int iterations, double *origin, double *T);
void vk_add_wrench_rates(const vk_model *m, const double *y, const double *force, const double *torque,
                         double *k);
double dcw_sphere_wrench(const double *prm, const double *pos, const double *vel, double rad, double *F,
                         double *M);   /* contact/body_track.c */
int dcw_contact_eval(int n, int stride, const double *in, const double *prm, const double *tab,
                     int n_u, int n_phi, double *out, double *acc);

typedef struct {
    int use_contact;                 /* 0: no wheel-rail contact (free flight, fixed wheelsets) */
    double r0h;                      /* axle height above the rail plane at the nominal position */
    const double *prm, *tab;         /* contact parameters and tables (WheelRailContact._prm, _data) */
    int n_u, n_phi;
    double *acc;                     /* contact diagnostics, accumulated like WheelRailContact.evaluate */
    double *cout;                    /* contact output buffer (field_layout(4)): force_N at 0, moment_Nm at 12 */
    int bt;                          /* bogie-frame part contacts present */
    double bt_gate, bt_limit;        /* BODY_TRACK_GATE_DEPTH_M; the rail-top bound of _body_track_engaged */
    int bt_n[2];                     /* parts per bogie (bodies 1, 2) */
    const double *bt_c;              /* their centres in the bogie frame, bogie 1 then bogie 2 (3 each) */
    double bt_r[2];                  /* the largest part radius per bogie */
    int ncp; const int *cpb; const double *cpl;   /* control points: body, local position */
    const double *bt_rad;            /* radius per part (bt_c's order) */
    const double *bt_prm;            /* the law's parameters (dcw_sphere_wrench) */
    double *bt_ovl;                  /* max= the parts' largest rail overlap (VehicleModel._bt_overlap_m) */
} vs_ctx;

/* VehicleModel._body_track_engaged at stage state y, after the stage's contact evaluation */
static int body_track_engaged(const vs_ctx *c, const double *y) {
    const double *cent = c->bt_c;
    if (!(c->acc[2] > c->bt_gate)) return 0;
    for (int q = 0; q < 2; q++) {
        int b = q + 1;
        double roll = y[21 + 3 * b + 1], pitch = y[21 + 3 * b + 2], cr = cos(roll);
        double r0 = -cr * sin(pitch), r1 = sin(roll), r2 = cr * cos(pitch), lo = INFINITY;
        for (int p = 0; p < c->bt_n[q]; p++, cent += 3) {
            double z = r0 * cent[0] + r1 * cent[1] + r2 * cent[2];
            if (z < lo) lo = z;
        }
        if (y[3 * b + 2] + lo - c->bt_r[q] < c->bt_limit) return 1;
    }
    return 0;
}

/* VehicleModel._body_track_wrench: global forces and torques (7 x 3, about the centres) of the bogie-frame
 * parts at state y, each part in the track frame at its arc length (projected twice from the mean reference
 * arc length s_ref of its bogie's wheelsets plus its x offset); max= the rail overlap into *bt_ovl. A part
 * whose lowest point is above the rail-top bound bt_limit (global z) touches nothing and is skipped. */
static void bt_wrench(const vs_ctx *c, const vk_model *m, const double *y, const double *s_ref, double *force,
                      double *torque) {
    const double *cent = c->bt_c, *rad = c->bt_rad;
    for (int i = 0; i < 3 * NB; i++) force[i] = torque[i] = 0.0;
    for (int q = 0; q < 2; q++) {
        const int b = q + 1;
        const double *r = y + 3 * b, *v = y + 42 + 3 * b, *w = y + 63 + 3 * b;
        double R[9], wg[3], s_mid = (s_ref[2 * q] + s_ref[2 * q + 1]) / 2.0;
        vk_rotation(y + 21 + 3 * b, R);
        for (int i = 0; i < 3; i++) wg[i] = R[3 * i] * w[0] + R[3 * i + 1] * w[1] + R[3 * i + 2] * w[2];
        for (int p = 0; p < c->bt_n[q]; p++, cent += 3, rad++) {
            double arm[3], cp[3], vc[3], o[3], T[9], e[3], pos[3], vel[3], F[3], M[3], s = 0.0, ovl;
            for (int i = 0; i < 3; i++) arm[i] = R[3 * i] * cent[0] + R[3 * i + 1] * cent[1] + R[3 * i + 2] * cent[2];
            for (int i = 0; i < 3; i++) cp[i] = r[i] + arm[i];
            if (cp[2] - *rad >= c->bt_limit) continue;    /* above every rail top (the bound of the gate): */
                                                          /* no force, no overlap */
            vc[0] = v[0] + (wg[1] * arm[2] - wg[2] * arm[1]);
            vc[1] = v[1] + (wg[2] * arm[0] - wg[0] * arm[2]);
            vc[2] = v[2] + (wg[0] * arm[1] - wg[1] * arm[0]);
            s = s_mid + arm[0];
            vk_track_frame(m, cp, &s, 2, o, T);
            for (int i = 0; i < 3; i++) e[i] = cp[i] - o[i];
            for (int i = 0; i < 3; i++) {
                pos[i] = T[i] * e[0] + T[3 + i] * e[1] + T[6 + i] * e[2];
                vel[i] = T[i] * vc[0] + T[3 + i] * vc[1] + T[6 + i] * vc[2];
            }
            ovl = dcw_sphere_wrench(c->bt_prm, pos, vel, *rad, F, M);
            if (ovl > *c->bt_ovl) *c->bt_ovl = ovl;
            for (int i = 0; i < 3; i++) {
                const double Fg = T[3 * i] * F[0] + T[3 * i + 1] * F[1] + T[3 * i + 2] * F[2];
                e[i] = Fg;
                force[3 * b + i] += Fg;
            }
            torque[3 * b + 0] += (T[0] * M[0] + T[1] * M[1] + T[2] * M[2]) + (arm[1] * e[2] - arm[2] * e[1]);
            torque[3 * b + 1] += (T[3] * M[0] + T[4] * M[1] + T[5] * M[2]) + (arm[2] * e[0] - arm[0] * e[2]);
            torque[3 * b + 2] += (T[6] * M[0] + T[7] * M[1] + T[8] * M[2]) + (arm[0] * e[1] - arm[1] * e[0]);
        }
    }
}

/* the bogie-frame part contacts at state y: global force and torque (7 x 3) out, and, when k is not NULL,
 * their accelerations added to the stage derivative k (84) (VehicleModel._body_track_add_derivative) */
void vs_body_track(const vk_model *m, const vs_ctx *c, const double *y, const double *s_ref, double *force,
                   double *torque, double *k) {
    bt_wrench(c, m, y, s_ref, force, torque);
    if (k) vk_add_wrench_rates(m, y, force, torque, k);
}

/* control-point positions and velocities (ncp x 6: x, y, z, vx, vy, vz), global (VehicleModel._cp_kinematics) */
void vs_cp_kinematics(const vs_ctx *c, const double *y, double *out) {
    double R[NB][9], wg[NB][3];
    for (int b = 0; b < NB; b++) {
        const double *w = y + 63 + 3 * b;
        vk_rotation(y + 21 + 3 * b, R[b]);
        for (int i = 0; i < 3; i++) wg[b][i] = R[b][3 * i] * w[0] + R[b][3 * i + 1] * w[1] + R[b][3 * i + 2] * w[2];
    }
    for (int p = 0; p < c->ncp; p++) {
        int b = c->cpb[p];
        const double *l = c->cpl + 3 * p, *r = y + 3 * b, *v = y + 42 + 3 * b, *W = wg[b];
        double arm[3];
        for (int i = 0; i < 3; i++) arm[i] = R[b][3 * i] * l[0] + R[b][3 * i + 1] * l[1] + R[b][3 * i + 2] * l[2];
        for (int i = 0; i < 3; i++) out[6 * p + i] = r[i] + arm[i];
        out[6 * p + 3] = v[0] + (W[1] * arm[2] - W[2] * arm[1]);
        out[6 * p + 4] = v[1] + (W[2] * arm[0] - W[0] * arm[2]);
        out[6 * p + 5] = v[2] + (W[0] * arm[1] - W[1] * arm[0]);
    }
}

/* One RK4 step of h from (t, y) into yn (s: the wheelsets' reference arc lengths of ref); 0, or 2 (non-finite
 * contact input) when the step cannot be done here. */
static int rk4(const vk_model *m, const vs_ctx *c, double t, double h, const double *y, const double *s,
               const double *ref, double traction, const double *fail, const double *cpF, int cp_active,
               double *yn) {
    static const double z12[12] = {0}, z36[36] = {0};
    double ys[NY], k[4][NY], fields[11 * NWS], T[36], ds[NWS], bf[3 * NB], bm[3 * NB];
    const double ts[4] = {t, t + 0.5 * h, t + 0.5 * h, t + h}, coef[3] = {0.5 * h, 0.5 * h, h};
    for (int i = 0; i < 4; i++) {
        const double *py = i == 0 ? y : ys;
        if (c->use_contact) {
            vk_kinematics(py, ref, c->r0h, fields, T, ds);
            if (dcw_contact_eval(NWS, NWS, fields, c->prm, c->tab, c->n_u, c->n_phi, c->cout, c->acc)) return 2;
            vk_rhs_m(m, ts[i], py, traction, fail, cpF, cp_active, 1, c->cout, c->cout + 12, T, k[i]);
            if (c->bt && body_track_engaged(c, py)) vs_body_track(m, c, py, s, bf, bm, k[i]);
        } else {
            vk_rhs_m(m, ts[i], py, traction, fail, cpF, cp_active, 0, z12, z12, z36, k[i]);
        }
        if (i < 3) vk_axpy(y, coef[i], k[i], ys);
    }
    vk_rk4_combine(y, h, k[0], k[1], k[2], k[3], yn);
    return 0;
}

/* n internal steps of h0 from time *t (the last one shortened to end at t_end only when the rest is shorter
 * than h0 by more than round-off, as VehicleModel.step), state y
 * (84), wheelset arc lengths s (4) and the track reference ref of s (4 x 9), all advanced in place; cp_out
 * (ncp x 6) receives the control-point kinematics when every step was done. Returns the number of steps
 * done; *why: 0 all done, 2 non-finite contact input (the step in question left to the caller, with the
 * contact diagnostics as before it). */
int vs_steps(const vk_model *m, const vs_ctx *c, double *t, double t_end, double h0, int n, double *y, double *s,
             double *ref, double traction, const double *fail, const double *cpF, int cp_active, double *cp_out,
             int *why) {
    double yn[NY];
    *why = 0;
    for (int i = 0; i < n; i++) {
        double h = h0, acc0 = c->acc ? c->acc[0] : 0.0, acc1 = c->acc ? c->acc[1] : 0.0;
        double ovl0 = c->bt ? *c->bt_ovl : 0.0;
        if (i == n - 1 && t_end - *t < h0 * (1.0 - 1e-9)) h = t_end - *t;   /* shorter by more than round-off */
        if (h <= 0) break;
        *why = rk4(m, c, *t, h, y, s, ref, traction, fail, cpF, cp_active, yn);
        if (*why) {
            if (c->acc) {       /* no contact: no diagnostics accumulator */
                c->acc[0] = acc0;
                c->acc[1] = acc1;
            }
            if (c->bt) *c->bt_ovl = ovl0;
            return i;
        }
        for (int q = 0; q < NY; q++) y[q] = yn[q];
        *t = *t + h;
        if (c->use_contact) vk_track_update(m, y, s, ref);
    }
    vs_cp_kinematics(c, y, cp_out);
    return n;
}

void vk_body_offsets(const vk_model *m, const double *y, double *s, int iterations, double *out);
void vk_output_extras(const vk_model *m, double t, const double *y, const double *fail, int nc, const int *cnt,
                      const double *allow, const int *stop, double *out);

/* Field offsets in the contact output buffer (field_layout(4) of contact/ckernel.py), set by vkernel.py. */
enum { VO_Q, VO_Y, VO_STATE, VO_DERAILED, VO_WHEEL_F, VO_GROUND_F, VO_NLAY };

/* VehicleModel.output_array on flat ground with the compiled default contact, in one call (the numpy path of
 * output_array is the reference; same operations in the same order, so bit-identical: tests/test_vstep.py).
 * out (1 + 16 NB + 32 + 7 + n_track): time; per body the state (r, angles, v, omega) and the track offsets s,
 * y, z, yaw (vk_body_offsets from the guess: the wheelsets' mean arc length s_ws (4) less their nominal x_nom
 * (NB), plus each body's x_nom); per wheel Q, Y, derailed, state of the contact at state y against the
 * reference ref (vk_kinematics, dcw_contact_eval into c->cout, the diagnostics accumulated into c->acc as
 * WheelRailContact.evaluate does); the extras traction, the bogie yaws relative to the carbody, diag[0..1]
 * (out-of-domain count, track overlap), the frame overlap and the largest of the two overlaps; the track
 * outputs of track.structure = 0: per wheel the rail force (wheel force less ground force) then zeros, the last
 * entry (speed loss) left to the caller. ds (4): the wheelsets' arc-length change from the reference. Returns
 * non-zero on non-finite contact input (out past the body outputs is then not written). */
int vs_outputs(const vk_model *m, const vs_ctx *c, double t, const double *y, const double *s_ws,
               const double *x_nom, const double *ref, const double *fail, int nc, const int *cnt,
               const double *allow, const int *stop, double traction, const double *diag, const int *lay,
               int n_track, double *out, double *ds) {
    double s[NB], offs[4 * NB], fields[11 * NWS], T[36], ext[3], mean;
    double *body = out + 1, *wheel = out + 1 + 16 * NB, *extra = wheel + 32, *track = extra + 7;
    const double *co = c->cout;
    out[0] = t;
    mean = (((s_ws[0] - x_nom[3]) + (s_ws[1] - x_nom[4])) + (s_ws[2] - x_nom[5])) + (s_ws[3] - x_nom[6]);
    mean = mean / 4.0;
    for (int b = 0; b < NB; b++) s[b] = mean + x_nom[b];
    vk_body_offsets(m, y, s, 4, offs);
    for (int b = 0; b < NB; b++) {
        for (int q = 0; q < 4; q++)
            for (int a = 0; a < 3; a++) body[16 * b + 3 * q + a] = y[21 * q + 3 * b + a];
        for (int r = 0; r < 4; r++) body[16 * b + 12 + r] = offs[r * NB + b];
    }
    vk_kinematics(y, ref, c->r0h, fields, T, ds);
    if (dcw_contact_eval(NWS, NWS, fields, c->prm, c->tab, c->n_u, c->n_phi, c->cout, c->acc)) return 2;
    for (int j = 0; j < 2 * NWS; j++) {
        wheel[4 * j + 0] = co[lay[VO_Q] + j];
        wheel[4 * j + 1] = co[lay[VO_Y] + j];
        wheel[4 * j + 2] = co[lay[VO_DERAILED] + j] != 0.0;
        wheel[4 * j + 3] = (double)(long long)co[lay[VO_STATE] + j];
    }
    vk_output_extras(m, t, y, fail, nc, cnt, allow, stop, ext);
    extra[0] = traction;
    extra[1] = ext[0];
    extra[2] = ext[1];
    extra[3] = diag[0];
    extra[4] = diag[1];
    extra[5] = ext[2];
    extra[6] = diag[1] > ext[2] ? diag[1] : ext[2];     /* Python's max(frame, overlap) */
    for (int i = 0; i < n_track; i++) track[i] = 0.0;
    for (int j = 0; j < 2 * NWS; j++)
        for (int a = 0; a < 3; a++)
            track[9 * j + a] = co[lay[VO_WHEEL_F] + 3 * j + a] - co[lay[VO_GROUND_F] + 3 * j + a];
    return 0;
}
