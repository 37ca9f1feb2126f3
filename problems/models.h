// The built-in problem models, listed once: problems.cpp registers each as
// a problem plugin, and generate_derivatives.cpp generates its derivative
// code (trajbench/codegen.h). TRAJBENCH_BUILTIN_MODELS(X) expands to
// X(Model) for each, separated by commas; the names are relative to
// trajbench::problems.
#ifndef TRAJBENCH_PROBLEMS_MODELS_H_
#define TRAJBENCH_PROBLEMS_MODELS_H_

#include "acrobot_swingup.h"
#include "arm_obstacle.h"
#include "arm_toss.h"
#include "brachistochrone.h"
#include "bryson_denham.h"
#include "car_maze.h"
#include "cartpole.h"
#include "double_integrator.h"
#include "double_integrator_mintime.h"
#include "dubins_car.h"
#include "goddard_rocket.h"
#include "kinematic_car.h"
#include "lqr_scalar.h"
#include "marionette.h"
#include "pendulum_swingup.h"
#include "point_mass_forest.h"
#include "van_der_pol.h"
#include "zermelo.h"

#define TRAJBENCH_BUILTIN_MODELS(X)                                         \
  X(DoubleIntegrator), X(DoubleIntegratorMinTime), X(LqrScalar),            \
      X(BrysonDenham), X(Brachistochrone), X(Zermelo), X(VanDerPol),        \
      X(GoddardRocket), X(Cartpole), X(PendulumSwingup), X(AcrobotSwingup), \
      X(ArmToss), X(KinematicCar), X(DubinsCar), X(CarMaze),                \
      X(PointMassForest), X(ArmObstacle), X(Marionette<10>)

#endif  // TRAJBENCH_PROBLEMS_MODELS_H_
