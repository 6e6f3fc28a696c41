/* sim_step.c — one time step in named stages: muscles -> drag -> integrate -> contact -> check.
 *
 *   muscles    read the joint angles, advance the neuro model to t + dt (it may sense the body's
 *              curvature), and set each joint's angular motor to the implicit spring-damper
 *              towards the preferred angle: CFM = 1/(k dt + c), Vel = k (theta* - theta)/(k dt + c),
 *              so that the motor torque is k (theta* - theta(t+dt)) - c omega(t+dt);
 *   drag       resistive-force drag of every segment (rft_force_linear / rft_force_power), split
 *              into explicit forces and the implicit rows described in sim.h;
 *   integrate  dWorldStep (ODE's direct solver), then project back into the plane;
 *   contact    the contacts of the new pose between parts of the body far apart along it, as
 *              joints for the next step; a pair missed in this step makes it start again
 *              (sim_contact.c);
 *   check      NaN/Inf, runaway drag power, shape error against the commanded posture.
 */
#define _DEFAULT_SOURCE /* M_PI */
#include "sim/sim.h"

#include <math.h>
#include <stdio.h>

#include "sim/sim_priv.h"

static void read_angles(const sim_model *m, sim_state *s) {
    int n = m->n;
    for (int i = 0; i < n; i++) {
        const dReal *q = dBodyGetQuaternion(s->body[i]);
        s->phi[i] = 2.0 * atan2(q[3], q[0]);
    }
    for (int j = 0; j < n - 1; j++) s->theta[j] = remainder(s->phi[j + 1] - s->phi[j], 2.0 * M_PI);
}

/* ---- muscles ------------------------------------------------------------------------------ */

void sim_joint_targets(const sim_model *m, const double *kappa, double *theta) {
    /* The joint between segments j and j+1 turns the body by the integral of the curvature over
     * its cell, from the middle of segment j to the middle of segment j+1 (where the centreline
     * has the segments' directions): l (kappa_j + l^2 kappa''/24) with kappa'' from the second
     * difference of the neighbouring joints (the nearest three at the ends). Point sampling,
     * l kappa_j, makes a wave's amplitude (kl)^2/24 too large: 2.7 % at 12 segments. */
    int nj = m->n - 1;
    double l = m->l;
    for (int j = 0; j < nj; j++) {
        int c = j < 1 ? 1 : j > nj - 2 ? nj - 2 : j;
        double d2 = kappa[c - 1] - 2.0 * kappa[c] + kappa[c + 1];
        theta[j] = l * (kappa[j] + d2 / 24.0);
    }
}

static void stage_muscles(const sim_model *m, sim_state *s) {
    int n = m->n;
    double l = m->l, dt = m->dt;
    read_angles(m, s);
    for (int j = 0; j < n - 1; j++) s->sensed[j] = s->theta[j] / l;
    neuro_step(m->neuro, s->neuro, dt, s->sensed, s->kappa);
    double den = m->kj * dt + m->cj;
    sim_joint_targets(m, s->kappa, s->theta_cmd);
    for (int j = 0; j < n - 1; j++) {
        double tc = s->theta_cmd[j];
        s->theta_cmd[j] = tc;
        dJointSetAMotorParam(s->amotor[j], dParamCFM, 1.0 / den);
        dJointSetAMotorParam(s->amotor[j], dParamVel, m->kj * (tc - s->theta[j]) / den);
    }
}

/* ---- drag ---------------------------------------------------------------------------------- */

/* Body velocity in the segment frame: tangential (towards the head), normal, spin. */
static void body_vel(dBodyID b, double phi, double *vt, double *vn, double *w, double *tx,
                     double *ty) {
    const dReal *v = dBodyGetLinearVel(b);
    const dReal *om = dBodyGetAngularVel(b);
    double c = cos(phi), sn = sin(phi);
    *tx = c;
    *ty = sn;
    *vt = v[0] * c + v[1] * sn;
    *vn = -v[0] * sn + v[1] * c;
    *w = om[2];
}

/* Secant coefficients f(u)/u of the power law at a point moving with (ut, un), L/s, |u| floored
 * (the model's units: force per length per L/s). */
static void secant(const sim_model *m, double ut, double un, double *ct, double *cn) {
    double at = fmax(fabs(ut), m->pw_umin), an = fmax(fabs(un), m->pw_umin);
    double ft, fn;
    rft_force_power(at * m->pw_uscale, an * m->pw_uscale, &m->pw, &ft, &fn, NULL, NULL);
    *ct = ft / at;
    *cn = fn / an;
}

/* Gauss-Legendre points on [-1, 1] for RFT along a segment */
static const double XG[3] = {0.0, -0.7745966692414834, 0.7745966692414834};
static const double WG[3] = {8.0 / 18.0, 5.0 / 18.0, 5.0 / 18.0};

/* The local tangent of the drag at every Gauss point, as an angle relative to its segment
 * (s->delta[3i + g]), from the geometry at the middle of the step (s->phim, s->thm).
 *   smooth     the tangent turns along the segment as the smooth body through the chain would:
 *              its angle is b s + c s^2 (s from -l/2 at the head end to +l/2 at the tail end),
 *              matching the bisectors of the two joints at the ends (b = (theta_h + theta_t)/(2l),
 *              c = (theta_t - theta_h)/l^2; at the body ends the neighbouring joint's angle is
 *              repeated). With the segment's material velocities this makes the chain's drag
 *              converge fastest to the continuum (the centreline's exact tangent with the same
 *              velocities is O((kl)^2) off: K fitted 14 % lower at 25 segments than at 100).
 *   reference  smooth plus the angle between the chord over +-h (h = 1/(reference_points - 1))
 *              and the tangent of the smooth centreline (sim_centreline.c) at that point: what the
 *              central differences of predict's skeletons see (h^2 psi''/6 inside, one-sided
 *              chords at the ends).
 *   segment    0: the straight segment. */
static void drag_tangents(const sim_model *m, sim_state *s) {
    int n = m->n;
    double l = m->l;
    sim_drag_quadrature q = m->def.drag.quadrature;
    if (q == SIM_QUAD_SEGMENT) {
        for (int k = 0; k < 3 * n; k++) s->delta[k] = 0;
        return;
    }
    for (int i = 0; i < n; i++) {
        double th = i > 0 ? s->thm[i - 1] : s->thm[0];
        double tt = i < n - 1 ? s->thm[i] : s->thm[n - 2];
        double b = (th + tt) / (2.0 * l), c = (tt - th) / (l * l);
        for (int g = 0; g < 3; g++) {
            double sg = 0.5 * l * XG[g];
            s->delta[3 * i + g] = b * sg + c * sg * sg;
        }
    }
    if (q != SIM_QUAD_REFERENCE) return;
    double *phi = s->cphi;
    phi[0] = s->phim[0];
    for (int j = 0; j < n - 1; j++) phi[j + 1] = phi[j] + s->thm[j];
    simc_spline(n, phi, s->cM, s->cwork);
    double h = 1.0 / (m->def.drag.reference_points - 1);
    for (int i = 0; i < n; i++)
        for (int g = 0; g < 3; g++) {
            double sg = (i + 0.5 + 0.5 * XG[g]) * l; /* arclength from the head */
            double chord = simc_chord_angle(n, phi, s->cM, sg, h);
            s->delta[3 * i + g] += remainder(chord - simc_psi(n, phi, s->cM, sg), 2.0 * M_PI);
        }
}

/* Drag matrix of segment i in its own frame: generalised force on (v_t, v_n, omega) is
 * -M (v_t, v_n, omega), M symmetric [tt tn tw; tn nn nw; tw nw ww] -> d[6] in that order.
 * RFT is integrated over the segment by 3-point Gauss quadrature; s runs from the head end
 * (-l/2) to the tail end (+l/2), a point there moves with v - s omega n and the force law sees
 * the local tangent at the angle s->delta (drag_tangents) to the segment. The force law itself
 * is rft_force_linear (or the secant of rft_force_power at the current velocity). */
static void drag_matrix(const sim_model *m, const sim_state *s, int i, double vt, double vn,
                        double w, double *d) {
    double l = m->l;
    int linear = m->def.drag.law == SIM_DRAG_LINEAR;
    for (int k = 0; k < 6; k++) d[k] = 0;
    for (int g = 0; g < 3; g++) {
        double sg = 0.5 * l * XG[g], wgt = l * WG[g];
        double del = s->delta[3 * i + g], cd = cos(del), sd = sin(del);
        /* local tangent tau = (cd, sd), normal nu = (-sd, cd) in the segment frame */
        double ct, cn;
        if (linear) {
            ct = m->lin_ct; /* rft_force_linear's coefficients, evaluated in sim_model_create */
            cn = m->lin_cn;
        } else {
            double ux = vt, uy = vn - sg * w; /* point velocity, segment frame */
            secant(m, ux * cd + uy * sd, -ux * sd + uy * cd, &ct, &cn);
        }
        /* C = ct tau tau' + cn nu nu' (2x2), A = [1 0 0; 0 1 -s]: M += w A' C A */
        double cxx = ct * cd * cd + cn * sd * sd, cyy = ct * sd * sd + cn * cd * cd;
        double cxy = (ct - cn) * cd * sd;
        d[0] += wgt * cxx;
        d[1] += wgt * cxy;
        d[2] += wgt * (-sg) * cxy;
        d[3] += wgt * cyy;
        d[4] += wgt * (-sg) * cyy;
        d[5] += wgt * sg * sg * cyy;
    }
}

static void stage_drag(const sim_model *m, sim_state *s) {
    const sim_def *d = &m->def;
    int n = m->n;
    double dt = m->dt;
    int implicit = d->drag.scheme == SIM_SCHEME_IMPLICIT;
    /* The drag's geometry at the middle of the step: the velocities the step solves for are
     * its averages (positions advance by dt v), so evaluating the drag on the start-of-step
     * posture lags it by dt/2, a first-order error in how the body's rigid motion follows its
     * shape (at 2 % agar and K = 100: 0.10 % in speed at dt = 1/60 s, 3 % in the K predict fits).
     * The segments are turned forward by their angular velocity over dt/2; the error is then
     * second order (0.07 % at 1/60 s, 0.005 % at 1/240 s). */
    for (int i = 0; i < n; i++) s->phim[i] = s->phi[i] + 0.5 * dt * dBodyGetAngularVel(s->body[i])[2];
    for (int j = 0; j < n - 1; j++) s->thm[j] = remainder(s->phim[j + 1] - s->phim[j], 2.0 * M_PI);
    drag_tangents(m, s);
    for (int i = 0; i < n; i++) {
        double vt, vn, w, tx, ty;
        dBodyID b = s->body[i];
        body_vel(b, s->phim[i], &vt, &vn, &w, &tx, &ty);
        double *M = s->drag + 6 * i;
        drag_matrix(m, s, i, vt, vn, w, M);
        double ft, fn, tq;
        if (implicit) {
            /* Backward Euler for the overdamped segment: the isotropic part iso of the
             * translational drag and the rotational drag are made implicit by adding iso dt to
             * the mass and M_ww dt to the moment of inertia while applying -iso v and -M_ww w
             * explicitly; the rest of the larger diagonal entry is one implicit linear-motor
             * row; the small off-diagonal couplings stay explicit (from this step's start). */
            double iso = fmin(M[0], M[3]), extra = fabs(M[0] - M[3]);
            dMass ms;
            dMassSetZero(&ms);
            double Izz = m->I_phys[i] + M[5] * dt;
            dMassSetParameters(&ms, m->m_phys[i] + iso * dt, 0, 0, 0, m->I_ax[i], Izz, Izz, 0, 0, 0);
            dBodySetMass(b, &ms);
            dJointID lm = s->lmotor[i];
            if (lm) {
                /* ODE takes the axis in world coordinates and stores it in the body frame */
                if (M[0] > M[3]) dJointSetLMotorAxis(lm, 0, 1, tx, ty, 0);
                else dJointSetLMotorAxis(lm, 0, 1, -ty, tx, 0);
                dJointSetLMotorParam(lm, dParamCFM, 1.0 / fmax(extra, 1e-12 * iso));
            }
            ft = iso * vt + M[1] * vn + M[2] * w;
            fn = iso * vn + M[1] * vt + M[4] * w;
            tq = M[5] * w + M[2] * vt + M[4] * vn;
        } else {
            ft = M[0] * vt + M[1] * vn + M[2] * w;
            fn = M[1] * vt + M[3] * vn + M[4] * w;
            tq = M[2] * vt + M[4] * vn + M[5] * w;
        }
        dBodyAddForce(b, -(ft * tx - fn * ty), -(ft * ty + fn * tx), 0);
        dBodyAddTorque(b, 0, 0, -tq);
    }
}

/* ---- integrate ------------------------------------------------------------------------------ */

static int stage_integrate(const sim_model *m, sim_state *s) {
    if (!dWorldStep(s->world, m->dt)) return -1;
    for (int i = 0; i < m->n; i++) {
        dBodyID b = s->body[i];
        const dReal *p = dBodyGetPosition(b);
        dBodySetPosition(b, p[0], p[1], 0);
        const dReal *q = dBodyGetQuaternion(b);
        double h = atan2(q[3], q[0]);
        dQuaternion qq = {cos(h), 0, 0, sin(h)};
        dBodySetQuaternion(b, qq);
        const dReal *v = dBodyGetLinearVel(b);
        dBodySetLinearVel(b, v[0], v[1], 0);
        const dReal *om = dBodyGetAngularVel(b);
        dBodySetAngularVel(b, 0, 0, om[2]);
    }
    return 0;
}

/* ---- check ---------------------------------------------------------------------------------- */

static int stage_check(const sim_model *m, sim_state *s, char *err, size_t errlen) {
    int n = m->n;
    const sim_def *d = &m->def;
    /* NaN / Inf */
    for (int i = 0; i < n; i++) {
        const dReal *p = dBodyGetPosition(s->body[i]);
        const dReal *q = dBodyGetQuaternion(s->body[i]);
        const dReal *v = dBodyGetLinearVel(s->body[i]);
        const dReal *w = dBodyGetAngularVel(s->body[i]);
        if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(q[0]) || !isfinite(q[3]) ||
            !isfinite(v[0]) || !isfinite(v[1]) || !isfinite(w[2])) {
            return wc_fail(WC_EUNSTABLE, err, errlen, "sim: t = %.4f s: segment %d is not finite (numerical blow-up; with "
                         "drag.scheme = explicit only steps below %.3g s are stable for sure)",
                         s->t, i + 1, sim_model_explicit_dt_limit(m));
        }
    }
    read_angles(m, s);
    /* drag power (energy dissipated per unit time), with this step's drag matrices */
    double P = 0;
    for (int i = 0; i < n; i++) {
        double vt, vn, w, tx, ty;
        body_vel(s->body[i], s->phi[i], &vt, &vn, &w, &tx, &ty);
        const double *M = s->drag + 6 * i;
        P += M[0] * vt * vt + M[3] * vn * vn + M[5] * w * w +
             2.0 * (M[1] * vt * vn + M[2] * vt * w + M[4] * vn * w);
    }
    s->power = P * m->power_to_W;
    /* shape error against the commanded posture */
    double e2 = 0;
    for (int j = 0; j < n - 1; j++) {
        double e = (s->theta[j] - s->theta_cmd[j]) / m->l;
        e2 += e * e;
    }
    s->shape_err = sqrt(e2 / (n - 1));
    if (s->shape_err > s->shape_err_max) s->shape_err_max = s->shape_err;
    if (s->power > s->power_max) s->power_max = s->power;
    if (!d->health.enabled) return WC_OK;
    if (!(P <= m->max_power)) {
        return wc_fail(WC_EUNSTABLE, err, errlen, "sim: t = %.4f s: drag power %.3g W exceeds the health limit %.3g W "
                     "(runaway energy: the body moves faster than %g L/s; with drag.scheme = "
                     "explicit only steps below %.3g s are stable for sure)",
                     s->t, s->power, m->max_power * m->power_to_W, d->health.max_speed_L_s,
                     sim_model_explicit_dt_limit(m));
    }
    /* a body in self-contact is held off its muscles' posture by the contact: that is physics,
     * not a failing step (NaN and runaway energy are still checked) */
    if (s->step_contacts == 0 && !(s->shape_err <= d->health.max_shape_error_per_L)) {
        return wc_fail(WC_EUNSTABLE, err, errlen, "sim: t = %.4f s: shape error %.3g /L (RMS curvature minus commanded) "
                     "exceeds the health limit %g /L (the body no longer follows its muscles: "
                     "unstable or too coarse a step, or muscles too weak for the drag)",
                     s->t, s->shape_err, d->health.max_shape_error_per_L);
    }
    return WC_OK;
}

int sim_step(const sim_model *m, sim_state *s, char *err, size_t errlen) {
    if (sim_ode_init()) {
        return wc_fail(WC_EODE, err, errlen, "sim: step: ODE could not be initialised");
    }
    int prof = m->def.step.profile;
    double t0 = prof ? wc_now() : 0, t1;
    stage_muscles(m, s);
    if (prof) { t1 = wc_now(); s->prof[0] += t1 - t0; t0 = t1; }
    /* drag -> integrate, then contact: the contacts of the new pose for the next step; a pair
     * that ended the step overlapping without a row in it was missed (its parts moved faster
     * than the speculative range allowed for), and the step is taken again from its start with
     * that pair constrained (sim_contact.c) */
    int contact = m->def.contact.enabled;
    if (contact) simx_snapshot(m, s);
    for (int attempt = 0;; attempt++) {
        stage_drag(m, s);
        if (prof) { t1 = wc_now(); s->prof[1] += t1 - t0; t0 = t1; }
        if (stage_integrate(m, s))
            return wc_fail(WC_ENOMEM, err, errlen, "sim: t = %.4f s: dWorldStep failed (out of memory)", s->t);
        if (prof) { t1 = wc_now(); s->prof[2] += t1 - t0; t0 = t1; }
        int missed = contact ? simx_detect(m, s) : 0;
        if (prof) { t1 = wc_now(); s->prof[3] += t1 - t0; t0 = t1; }
        if (!missed || attempt >= 2) break;
        simx_rewind(m, s);
    }
    s->step_contacts = s->ncontacts;
    if (s->step_contacts) s->contact_steps++;
    if (contact) simx_commit(m, s);
    s->steps++;
    s->t = (double)s->steps * m->dt;
    if (prof) { t1 = wc_now(); s->prof[3] += t1 - t0; t0 = t1; }
    int rc = stage_check(m, s, err, errlen);
    if (prof) { t1 = wc_now(); s->prof[4] += t1 - t0; }
    return rc;
}
