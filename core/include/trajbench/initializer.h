// Initializer plugins: problem + grid -> initial trajectory.
//
// An initializer may also describe its guess: planning time, whether a
// planner's solution was exact, the seed it used. The host records those
// figures with the run beside its own measurements of the guess (defect,
// re-simulation, obstacle clearance), which it computes itself from the
// returned trajectory.
#ifndef TRAJBENCH_INITIALIZER_H_
#define TRAJBENCH_INITIALIZER_H_

#include <string>
#include <utility>
#include <vector>

#include "trajbench/problem.h"
#include "trajbench/trajectory.h"
#include "trajbench/transcription.h"

namespace trajbench {

// What an initializer says about its guess. Names are snake_case; figures
// carry their unit in the name where they have one (planning_time_s).
struct InitializerReport {
  std::vector<std::pair<std::string, double>> figures;
  std::vector<std::pair<std::string, std::string>> notes;

  void Figure(std::string name, double value) {
    figures.emplace_back(std::move(name), value);
  }
  void Note(std::string name, std::string value) {
    notes.emplace_back(std::move(name), std::move(value));
  }
};

class Initializer {
 public:
  virtual ~Initializer() = default;
  // Fills *guess with a trajectory on the grid's knots over the problem's
  // horizon (the guess of t_f for a free final time), and *report (never
  // null, empty on entry) with what the initializer measured. False on
  // failure, with the reason in *error; the report is kept either way.
  virtual bool Initialize(const Problem& problem, const Grid& grid,
                          Trajectory* guess, InitializerReport* report,
                          std::string* error) noexcept = 0;
};

// What initializer authors derive from: DoInitialize may throw; the message
// of the exception is the failure's reason.
class InitializerBase : public Initializer {
 public:
  bool Initialize(const Problem& problem, const Grid& grid, Trajectory* guess,
                  InitializerReport* report,
                  std::string* error) noexcept final {
    try {
      *guess = DoInitialize(problem, grid, report);
      return true;
    } catch (const std::exception& e) {
      *error = e.what();
    } catch (...) {
      *error = "unknown exception";
    }
    return false;
  }

 protected:
  virtual Trajectory DoInitialize(const Problem& problem, const Grid& grid,
                                  InitializerReport* report) = 0;
};

}  // namespace trajbench

#endif  // TRAJBENCH_INITIALIZER_H_
