// The built-in problem library: one plugin library holding every problem of
// this folder. Each problem is one header (its model, written once,
// templated on the scalar); this file registers them.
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
#include "trajbench/plugin.h"
#include "van_der_pol.h"
#include "zermelo.h"

namespace p = trajbench::problems;

TRAJBENCH_PLUGIN(
    trajbench::OcpProblem<p::DoubleIntegrator>,
    trajbench::OcpProblem<p::DoubleIntegratorMinTime>,
    trajbench::OcpProblem<p::LqrScalar>, trajbench::OcpProblem<p::BrysonDenham>,
    trajbench::OcpProblem<p::Brachistochrone>,
    trajbench::OcpProblem<p::Zermelo>, trajbench::OcpProblem<p::VanDerPol>,
    trajbench::OcpProblem<p::GoddardRocket>, trajbench::OcpProblem<p::Cartpole>,
    trajbench::OcpProblem<p::PendulumSwingup>,
    trajbench::OcpProblem<p::AcrobotSwingup>, trajbench::OcpProblem<p::ArmToss>,
    trajbench::OcpProblem<p::KinematicCar>, trajbench::OcpProblem<p::DubinsCar>,
    trajbench::OcpProblem<p::CarMaze>,
    trajbench::OcpProblem<p::PointMassForest>,
    trajbench::OcpProblem<p::ArmObstacle>,
    trajbench::OcpProblem<p::Marionette<10>>);
