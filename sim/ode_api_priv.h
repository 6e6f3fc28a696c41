/* ode_api_priv.h — the ODE entry points sim/ calls (every file of sim/, through sim_priv.h), from a table that
 * sim_ode_load() fills with dlopen on first use (base/base_dl_priv.h says why and how): include this
 * instead of <ode/ode.h>, and call sim_ode_load() at the gate (sim_ode_init) before any call.
 * A new ODE call needs its name in SIM_ODE_SYMS and a #define line below; until both are there
 * the link fails (ODE is not linked). */
#ifndef WORMCRAWL_SIM_ODE_API_PRIV_H
#define WORMCRAWL_SIM_ODE_API_PRIV_H

#include <ode/ode.h>
#include <stddef.h>

#define SIM_ODE_SYMS(X) \
    X(dAllocateODEDataForThread) \
    X(dBodyAddForce) \
    X(dBodyAddTorque) \
    X(dBodyCreate) \
    X(dBodyGetAngularVel) \
    X(dBodyGetLinearVel) \
    X(dBodyGetPosition) \
    X(dBodyGetQuaternion) \
    X(dBodySetAngularVel) \
    X(dBodySetFiniteRotationAxis) \
    X(dBodySetFiniteRotationMode) \
    X(dBodySetGyroscopicMode) \
    X(dBodySetLinearVel) \
    X(dBodySetMass) \
    X(dBodySetPosition) \
    X(dBodySetQuaternion) \
    X(dCollide) \
    X(dCreateCapsule) \
    X(dGeomCapsuleSetParams) \
    X(dGeomGetBody) \
    X(dGeomGetData) \
    X(dGeomSetBody) \
    X(dGeomSetData) \
    X(dGeomSetOffsetPosition) \
    X(dGeomSetOffsetRotation) \
    X(dInitODE2) \
    X(dJointAttach) \
    X(dJointCreateAMotor) \
    X(dJointCreateContact) \
    X(dJointCreateDBall) \
    X(dJointCreateLMotor) \
    X(dJointGroupCreate) \
    X(dJointGroupDestroy) \
    X(dJointGroupEmpty) \
    X(dJointSetAMotorAxis) \
    X(dJointSetAMotorMode) \
    X(dJointSetAMotorNumAxes) \
    X(dJointSetAMotorParam) \
    X(dJointSetDBallAnchor1) \
    X(dJointSetDBallAnchor2) \
    X(dJointSetLMotorAxis) \
    X(dJointSetLMotorNumAxes) \
    X(dJointSetLMotorParam) \
    X(dMassSetParameters) \
    X(dMassSetZero) \
    X(dSetMessageHandler) \
    X(dSimpleSpaceCreate) \
    X(dSpaceCollide) \
    X(dSpaceDestroy) \
    X(dThreadingAllocateSelfThreadedImplementation) \
    X(dThreadingFreeImplementation) \
    X(dThreadingImplementationGetFunctions) \
    X(dWorldCreate) \
    X(dWorldDestroy) \
    X(dWorldSetAngularDamping) \
    X(dWorldSetAutoDisableFlag) \
    X(dWorldSetCFM) \
    X(dWorldSetERP) \
    X(dWorldSetGravity) \
    X(dWorldSetLinearDamping) \
    X(dWorldSetStepThreadingImplementation) \
    X(dWorldStep) \
    /* end */

typedef struct sim_ode_api {
#define SIM_ODE_MEMBER(s) __typeof__(&s) s;
    SIM_ODE_SYMS(SIM_ODE_MEMBER)
#undef SIM_ODE_MEMBER
} sim_ode_api;

extern sim_ode_api sim_ode;

/* Open ODE once per process: WC_OK, or WC_EOPEN with a one-line message. Thread-safe. */
int sim_ode_load(char *err, size_t errlen);

#ifndef SIM_ODE_NO_REDIRECT
#define dAllocateODEDataForThread (*sim_ode.dAllocateODEDataForThread)
#define dBodyAddForce (*sim_ode.dBodyAddForce)
#define dBodyAddTorque (*sim_ode.dBodyAddTorque)
#define dBodyCreate (*sim_ode.dBodyCreate)
#define dBodyGetAngularVel (*sim_ode.dBodyGetAngularVel)
#define dBodyGetLinearVel (*sim_ode.dBodyGetLinearVel)
#define dBodyGetPosition (*sim_ode.dBodyGetPosition)
#define dBodyGetQuaternion (*sim_ode.dBodyGetQuaternion)
#define dBodySetAngularVel (*sim_ode.dBodySetAngularVel)
#define dBodySetFiniteRotationAxis (*sim_ode.dBodySetFiniteRotationAxis)
#define dBodySetFiniteRotationMode (*sim_ode.dBodySetFiniteRotationMode)
#define dBodySetGyroscopicMode (*sim_ode.dBodySetGyroscopicMode)
#define dBodySetLinearVel (*sim_ode.dBodySetLinearVel)
#define dBodySetMass (*sim_ode.dBodySetMass)
#define dBodySetPosition (*sim_ode.dBodySetPosition)
#define dBodySetQuaternion (*sim_ode.dBodySetQuaternion)
#define dCollide (*sim_ode.dCollide)
#define dCreateCapsule (*sim_ode.dCreateCapsule)
#define dGeomCapsuleSetParams (*sim_ode.dGeomCapsuleSetParams)
#define dGeomGetBody (*sim_ode.dGeomGetBody)
#define dGeomGetData (*sim_ode.dGeomGetData)
#define dGeomSetBody (*sim_ode.dGeomSetBody)
#define dGeomSetData (*sim_ode.dGeomSetData)
#define dGeomSetOffsetPosition (*sim_ode.dGeomSetOffsetPosition)
#define dGeomSetOffsetRotation (*sim_ode.dGeomSetOffsetRotation)
#define dInitODE2 (*sim_ode.dInitODE2)
#define dJointAttach (*sim_ode.dJointAttach)
#define dJointCreateAMotor (*sim_ode.dJointCreateAMotor)
#define dJointCreateContact (*sim_ode.dJointCreateContact)
#define dJointCreateDBall (*sim_ode.dJointCreateDBall)
#define dJointCreateLMotor (*sim_ode.dJointCreateLMotor)
#define dJointGroupCreate (*sim_ode.dJointGroupCreate)
#define dJointGroupDestroy (*sim_ode.dJointGroupDestroy)
#define dJointGroupEmpty (*sim_ode.dJointGroupEmpty)
#define dJointSetAMotorAxis (*sim_ode.dJointSetAMotorAxis)
#define dJointSetAMotorMode (*sim_ode.dJointSetAMotorMode)
#define dJointSetAMotorNumAxes (*sim_ode.dJointSetAMotorNumAxes)
#define dJointSetAMotorParam (*sim_ode.dJointSetAMotorParam)
#define dJointSetDBallAnchor1 (*sim_ode.dJointSetDBallAnchor1)
#define dJointSetDBallAnchor2 (*sim_ode.dJointSetDBallAnchor2)
#define dJointSetLMotorAxis (*sim_ode.dJointSetLMotorAxis)
#define dJointSetLMotorNumAxes (*sim_ode.dJointSetLMotorNumAxes)
#define dJointSetLMotorParam (*sim_ode.dJointSetLMotorParam)
#define dMassSetParameters (*sim_ode.dMassSetParameters)
#define dMassSetZero (*sim_ode.dMassSetZero)
#define dSetMessageHandler (*sim_ode.dSetMessageHandler)
#define dSimpleSpaceCreate (*sim_ode.dSimpleSpaceCreate)
#define dSpaceCollide (*sim_ode.dSpaceCollide)
#define dSpaceDestroy (*sim_ode.dSpaceDestroy)
#define dThreadingAllocateSelfThreadedImplementation (*sim_ode.dThreadingAllocateSelfThreadedImplementation)
#define dThreadingFreeImplementation (*sim_ode.dThreadingFreeImplementation)
#define dThreadingImplementationGetFunctions (*sim_ode.dThreadingImplementationGetFunctions)
#define dWorldCreate (*sim_ode.dWorldCreate)
#define dWorldDestroy (*sim_ode.dWorldDestroy)
#define dWorldSetAngularDamping (*sim_ode.dWorldSetAngularDamping)
#define dWorldSetAutoDisableFlag (*sim_ode.dWorldSetAutoDisableFlag)
#define dWorldSetCFM (*sim_ode.dWorldSetCFM)
#define dWorldSetERP (*sim_ode.dWorldSetERP)
#define dWorldSetGravity (*sim_ode.dWorldSetGravity)
#define dWorldSetLinearDamping (*sim_ode.dWorldSetLinearDamping)
#define dWorldSetStepThreadingImplementation (*sim_ode.dWorldSetStepThreadingImplementation)
#define dWorldStep (*sim_ode.dWorldStep)
#endif
#endif
