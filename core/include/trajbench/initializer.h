// Initializer plugins: problem + grid -> initial trajectory.
#ifndef TRAJBENCH_INITIALIZER_H_
#define TRAJBENCH_INITIALIZER_H_

#include <string>

#include "trajbench/problem.h"
#include "trajbench/trajectory.h"
#include "trajbench/transcription.h"

namespace trajbench {

class Initializer {
 public:
  virtual ~Initializer() = default;
  // Fills *guess with a trajectory on the grid's knots over the problem's
  // horizon (the guess of t_f for a free final time). False on failure,
  // with the reason in *error.
  virtual bool Initialize(const Problem& problem, const Grid& grid,
                          Trajectory* guess, std::string* error) noexcept = 0;
};

// What initializer authors derive from: DoInitialize may throw.
class InitializerBase : public Initializer {
 public:
  bool Initialize(const Problem& problem, const Grid& grid, Trajectory* guess,
                  std::string* error) noexcept final {
    try {
      *guess = DoInitialize(problem, grid);
      return true;
    } catch (const std::exception& e) {
      *error = e.what();
    } catch (...) {
      *error = "unknown exception";
    }
    return false;
  }

 protected:
  virtual Trajectory DoInitialize(const Problem& problem, const Grid& grid) = 0;
};

}  // namespace trajbench

#endif  // TRAJBENCH_INITIALIZER_H_
