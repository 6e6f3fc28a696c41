/* sim_state.c — ODE initialisation, building a state's own ODE world (bodies, pin joints,
 * angular motors for the muscles, linear motors for the implicit drag) and posing the body.
 * Constraint rows per step: 2 per joint (pin), 1 per joint (muscle motor), 1 per segment
 * (implicit normal drag): 4N - 3 for N segments. */
#define _DEFAULT_SOURCE /* M_PI */
#include "sim/sim.h"

#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim/sim_priv.h"

/* ---- ODE: once per process, data per thread -------------------------------------------- */

static pthread_once_t g_once = PTHREAD_ONCE_INIT;
static int g_ode_ok = 0;

/* ODE prints warnings (e.g. from its LCP solver) through dMessage; library code stays quiet. */
static void quiet_message(int num, const char *msg, va_list ap) {
    (void)num;
    (void)msg;
    (void)ap;
}

static char g_ode_err[512];

static void ode_once(void) {
    /* libode is opened here, the first time a simulation needs it (sim/ode_api_priv.h) */
    if (sim_ode_load(g_ode_err, sizeof g_ode_err) != WC_OK) return;
    g_ode_ok = dInitODE2(0) != 0;
    if (!g_ode_ok) snprintf(g_ode_err, sizeof g_ode_err, "dInitODE2 failed");
    if (g_ode_ok) dSetMessageHandler(quiet_message);
}

int sim_ode_init(void) {
    static _Thread_local int tl_ready = 0;
    pthread_once(&g_once, ode_once);
    if (!g_ode_ok) return -1;
    if (!tl_ready) {
        if (!dAllocateODEDataForThread(dAllocateMaskAll)) return -1;
        tl_ready = 1;
    }
    return 0;
}

/* ---- state ------------------------------------------------------------------------------- */

/* Masses of one body: translational m, inertia about z (and the tilt axis) Izz, about the
 * segment axis Iax, all internal units. */
static void set_mass(dBodyID b, double m, double Izz, double Iax) {
    dMass ms;
    dMassSetZero(&ms);
    dMassSetParameters(&ms, m, 0, 0, 0, Iax, Izz, Izz, 0, 0, 0);
    dBodySetMass(b, &ms);
}

/* Direction of the chain described by vertices p (n+1 points), as sim_skeleton_heading. */
static double chain_heading(const double *px, const double *py, int npts) {
    return sim_skeleton_heading(px, py, npts);
}

/* The segments' bodies, straight along -x from the head at the origin (head pointing +x; joint
 * anchors are stored in body coordinates, so the joints are attached here and the pose comes
 * after), each with its normal-velocity motor under the implicit scheme. */
static void create_bodies(const sim_model *m, sim_state *s) {
    const sim_def *d = &m->def;
    const int n = m->n;
    const double l = m->l;
    const int implicit = d->drag.scheme == SIM_SCHEME_IMPLICIT, linear = d->drag.law == SIM_DRAG_LINEAR;
    for (int i = 0; i < n; i++) {
        dBodyID b = dBodyCreate(s->world);
        s->body[i] = b;
        dBodySetPosition(b, -(i + 0.5) * l, 0, 0);
        /* the implicit scheme sets the augmented masses every step (stage_drag) */
        set_mass(b, m->m_phys[i], m->I_phys[i], m->I_ax[i]);
        dBodySetGyroscopicMode(b, 0);
        dBodySetFiniteRotationMode(b, 1);
        dBodySetFiniteRotationAxis(b, 0, 0, 1);
        if (implicit && (!linear || d->drag.ratio > 1.0 || d->drag.quadrature == SIM_QUAD_SMOOTH)) {
            dJointID lm = dJointCreateLMotor(s->world, 0);
            dJointAttach(lm, b, 0);
            dJointSetLMotorNumAxes(lm, 1);
            dJointSetLMotorAxis(lm, 0, 1, 0, 1, 0); /* body-fixed normal */
            dJointSetLMotorParam(lm, dParamFMax, dInfinity);
            dJointSetLMotorParam(lm, dParamVel, 0);
            s->lmotor[i] = lm;
        }
    }
}

/* The joints between segments: a planar pin from two distance rows, and the angular motor that
 * carries the joint's stiffness and damping. */
static void create_joints(const sim_model *m, sim_state *s) {
    const int n = m->n;
    const double l = m->l, dt = m->dt;
    for (int j = 0; j < n - 1; j++) {
        /* A planar pin joint from two distance constraints (ODE's DBall joint, one row each):
         * the joint point P on segment j+1 keeps its distance l/2 from two points of segment j,
         * its centre (a row along the tangent) and P + (l/2) n (a row along the normal). Unlike
         * a ball joint this adds no out-of-plane row: 2 rows instead of 3, which makes the
         * direct solver about twice as fast. */
        double pjx = -(j + 1) * l;
        dJointID d1 = dJointCreateDBall(s->world, 0);
        dJointAttach(d1, s->body[j], s->body[j + 1]);
        dJointSetDBallAnchor1(d1, pjx + 0.5 * l, 0, 0);
        dJointSetDBallAnchor2(d1, pjx, 0, 0);
        dJointID d2 = dJointCreateDBall(s->world, 0);
        dJointAttach(d2, s->body[j], s->body[j + 1]);
        dJointSetDBallAnchor1(d2, pjx, 0.5 * l, 0);
        dJointSetDBallAnchor2(d2, pjx, 0, 0);
        s->ball[2 * j] = d1;
        s->ball[2 * j + 1] = d2;
        dJointID am = dJointCreateAMotor(s->world, 0);
        dJointAttach(am, s->body[j + 1], s->body[j]); /* rate = omega_{j+1} - omega_j */
        dJointSetAMotorMode(am, dAMotorUser);
        dJointSetAMotorNumAxes(am, 1);
        dJointSetAMotorAxis(am, 0, 0, 0, 0, 1);
        dJointSetAMotorParam(am, dParamFMax, dInfinity);
        dJointSetAMotorParam(am, dParamVel, 0);
        dJointSetAMotorParam(am, dParamCFM, 1.0 / (m->kj * dt + m->cj));
        s->amotor[j] = am;
    }
}

/* Pose in the commanded posture at t = 0: heading0_rad, centroid at (x0_um, y0_um), at rest. */
static void pose_initial(const sim_model *m, sim_state *s) {
    const sim_def *d = &m->def;
    const int n = m->n;
    const double l = m->l;
    neuro_preferred(m->neuro, s->neuro, s->kappa);
    double *phi = s->phi;
    phi[0] = 0.0;
    sim_joint_targets(m, s->kappa, s->theta_cmd);
    for (int j = 0; j < n - 1; j++) phi[j + 1] = phi[j] + s->theta_cmd[j];
    s->px[0] = 0;
    s->py[0] = 0;
    for (int i = 0; i < n; i++) {
        s->px[i + 1] = s->px[i] - l * cos(phi[i]);
        s->py[i + 1] = s->py[i] - l * sin(phi[i]);
    }
    double rot = d->heading0_rad - chain_heading(s->px, s->py, n + 1);
    double cr = cos(rot), sr = sin(rot);
    double cxs = 0, cys = 0;
    for (int i = 0; i < n; i++) {
        cxs += 0.5 * (s->px[i] + s->px[i + 1]);
        cys += 0.5 * (s->py[i] + s->py[i + 1]);
    }
    cxs /= n;
    cys /= n;
    double x0 = d->x0_um / d->body.length_um, y0 = d->y0_um / d->body.length_um;
    for (int i = 0; i < n; i++) {
        double cx = 0.5 * (s->px[i] + s->px[i + 1]) - cxs, cy = 0.5 * (s->py[i] + s->py[i + 1]) - cys;
        double p = phi[i] + rot;
        dBodySetPosition(s->body[i], x0 + cr * cx - sr * cy, y0 + sr * cx + cr * cy, 0);
        dQuaternion q = {cos(0.5 * p), 0, 0, sin(0.5 * p)};
        dBodySetQuaternion(s->body[i], q);
        dBodySetLinearVel(s->body[i], 0, 0, 0);
        dBodySetAngularVel(s->body[i], 0, 0, 0);
    }
}

int sim_state_create(const sim_model *m, sim_state **out, char *err, size_t errlen) {
    if (out) *out = NULL;
    if (!m || !out) return wc_error(WC_EARG, err, errlen, "sim", "state", "missing argument");
    if (sim_ode_init())
        return wc_error(WC_EODE, err, errlen, "sim", "state", "ODE could not be initialised: %s",
                        g_ode_err[0] ? g_ode_err : "no ODE data for this thread");
    int n = m->n;
    sim_state *s = calloc(1, sizeof *s);
    if (!s) return wc_error(WC_ENOMEM, err, errlen, "sim", "state", "out of memory");
    s->body = calloc((size_t)n, sizeof(dBodyID));
    s->ball = calloc(2 * (size_t)n, sizeof(dJointID));
    s->amotor = calloc((size_t)n, sizeof(dJointID));
    s->lmotor = calloc((size_t)n, sizeof(dJointID));
    s->phi = calloc((size_t)n, sizeof(double));
    s->theta = calloc((size_t)n, sizeof(double));
    s->phim = calloc((size_t)n, sizeof(double));
    s->thm = calloc((size_t)n, sizeof(double));
    s->sensed = calloc((size_t)n, sizeof(double));
    s->kappa = calloc((size_t)n, sizeof(double));
    s->theta_cmd = calloc((size_t)n, sizeof(double));
    s->px = calloc((size_t)n + 1, sizeof(double));
    s->py = calloc((size_t)n + 1, sizeof(double));
    s->drag = calloc(6 * (size_t)n, sizeof(double));
    s->cphi = calloc((size_t)n, sizeof(double));
    s->cM = calloc((size_t)n, sizeof(double));
    s->cwork = calloc(2 * (size_t)n, sizeof(double));
    s->delta = calloc(3 * (size_t)n, sizeof(double));
    if (!s->body || !s->ball || !s->amotor || !s->lmotor || !s->phi || !s->theta || !s->phim || !s->thm || !s->sensed ||
        !s->kappa || !s->theta_cmd || !s->px || !s->py || !s->drag || !s->cphi || !s->cM || !s->cwork || !s->delta) {
        sim_state_free(s);
        return wc_error(WC_ENOMEM, err, errlen, "sim", "state", "out of memory");
    }
    int rc = neuro_state_create(m->neuro, 0.0, &s->neuro, err, errlen);
    if (rc) {
        sim_state_free(s);
        return rc; /* neuro's own status and message */
    }
    const sim_def *d = &m->def;

    s->world = dWorldCreate();
    if (!s->world) {
        sim_state_free(s);
        return wc_error(WC_EODE, err, errlen, "sim", "state", "dWorldCreate failed");
    }
    /* ODE's default step threading is one process-wide object with fake (non-)locks: two worlds
     * stepped at once in different threads corrupt its job lists. Give each world its own. */
    s->threading = dThreadingAllocateSelfThreadedImplementation();
    if (!s->threading) {
        sim_state_free(s);
        return wc_error(WC_EODE, err, errlen, "sim", "state", "dThreadingAllocateSelfThreadedImplementation failed");
    }
    dWorldSetStepThreadingImplementation(s->world, dThreadingImplementationGetFunctions(s->threading), s->threading);
    dWorldSetGravity(s->world, 0, 0, 0);
    dWorldSetERP(s->world, d->step.erp);
    dWorldSetCFM(s->world, 1e-10);
    dWorldSetAutoDisableFlag(s->world, 0);
    dWorldSetLinearDamping(s->world, 0);
    dWorldSetAngularDamping(s->world, 0);

    create_bodies(m, s);
    create_joints(m, s);

    if (simx_create(m, s)) {
        sim_state_free(s);
        return wc_error(WC_ENOMEM, err, errlen, "sim", "state", "out of memory (contact geometry)");
    }

    pose_initial(m, s);
    s->steps = 0;
    s->t = 0;
    if (d->contact.enabled) { /* the contacts of the initial pose, for the first step */
        s->cinit = 1;
        simx_detect(m, s);
        s->cinit = 0;
        simx_commit(m, s);
    }
    *out = s;
    return WC_OK;
}

void sim_state_free(sim_state *s) {
    if (!s) return;
    simx_free(s);
    if (s->world) dWorldDestroy(s->world); /* destroys its bodies and joints */
    if (s->threading) dThreadingFreeImplementation(s->threading);
    neuro_state_free(s->neuro);
    free(s->body);
    free(s->ball);
    free(s->amotor);
    free(s->lmotor);
    free(s->phi);
    free(s->theta);
    free(s->phim);
    free(s->thm);
    free(s->sensed);
    free(s->kappa);
    free(s->theta_cmd);
    free(s->px);
    free(s->py);
    free(s->drag);
    free(s->cphi);
    free(s->cM);
    free(s->cwork);
    free(s->delta);
    free(s);
}

double sim_state_time(const sim_state *s) { return s->t; }
long sim_state_steps(const sim_state *s) { return s->steps; }

void sim_state_health(const sim_state *s, double *shape_error_per_L, double *power_W) {
    if (shape_error_per_L) *shape_error_per_L = s->shape_err;
    if (power_W) *power_W = s->power;
}

void sim_state_health_max(const sim_state *s, double *shape_error_per_L, double *power_W) {
    if (shape_error_per_L) *shape_error_per_L = s->shape_err_max;
    if (power_W) *power_W = s->power_max;
}

void sim_state_profile(const sim_state *s, double out[SIM_NSTAGES]) {
    for (int i = 0; i < SIM_NSTAGES; i++) out[i] = s->prof[i];
}

void sim_state_contacts(const sim_state *s, int *last_contacts, long *contact_steps, long *rewinds,
                        double *max_overlap_um) {
    if (last_contacts) *last_contacts = s->step_contacts;
    if (rewinds) *rewinds = s->rewinds;
    if (contact_steps) *contact_steps = s->contact_steps;
    if (max_overlap_um) *max_overlap_um = s->overlap_max_um;
}
