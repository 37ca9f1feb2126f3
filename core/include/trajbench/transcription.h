// Transcription plugins: problem + grid + guess -> sparse NLP, and the NLP's
// point -> continuous trajectory (TranscribedNlp::ToTrajectory).
#ifndef TRAJBENCH_TRANSCRIPTION_H_
#define TRAJBENCH_TRANSCRIPTION_H_

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajbench/nlp.h"
#include "trajbench/problem.h"
#include "trajbench/trajectory.h"

namespace trajbench {

// The mesh, in normalized time: knots tau_0 = 0 < tau_1 < ... < tau_N = 1,
// mapped to t_k = t_0 + tau_k (t_f - t_0). N = intervals().
struct Grid {
  std::vector<double> tau;

  static Grid Uniform(int intervals);
  int intervals() const { return static_cast<int>(tau.size()) - 1; }
  // Empty if tau is a valid grid, else what is wrong.
  std::string Validate() const;
  // Knot times in seconds for the horizon [t0, tf].
  std::vector<double> Times(double t0, double tf) const;
};

// The boundary interface. Returned NLPs belong to the caller, who deletes
// them through the virtual destructor (which runs in the plugin that made
// them); `problem` must outlive the NLP.
class Transcription {
 public:
  virtual ~Transcription() = default;
  // Null on failure, with the reason in *error.
  virtual TranscribedNlp* Transcribe(const Problem& problem, const Grid& grid,
                                     const Trajectory& guess,
                                     std::string* error) noexcept = 0;
};

// What transcription authors derive from: DoTranscribe may throw, and
// receives a valid grid and a valid guess of the problem's dimensions.
class TranscriptionBase : public Transcription {
 public:
  TranscribedNlp* Transcribe(const Problem& problem, const Grid& grid,
                             const Trajectory& guess,
                             std::string* error) noexcept final {
    try {
      // Inputs every transcription relies on, checked once here.
      std::string bad = grid.Validate();
      if (bad.empty()) bad = guess.Validate();
      if (bad.empty() && (guess.nx != problem.info().nx() ||
                          guess.nu != problem.info().nu())) {
        bad = "the guess's dimensions do not match the problem";
      }
      if (!bad.empty()) throw std::invalid_argument(bad);
      return DoTranscribe(problem, grid, guess).release();
    } catch (const std::exception& e) {
      *error = e.what();
    } catch (...) {
      *error = "unknown exception";
    }
    return nullptr;
  }

 protected:
  virtual std::unique_ptr<TranscribedNlp> DoTranscribe(
      const Problem& problem, const Grid& grid, const Trajectory& guess) = 0;
};

}  // namespace trajbench

#endif  // TRAJBENCH_TRANSCRIPTION_H_
