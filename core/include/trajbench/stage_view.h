// The stage view of a transcribed NLP (StageView in nlp.h): its check, and
// the one way a transcription gives its NLP one.
#ifndef TRAJBENCH_STAGE_VIEW_H_
#define TRAJBENCH_STAGE_VIEW_H_

#include <memory>
#include <string>
#include <vector>

#include "trajbench/nlp.h"

namespace trajbench {

// What is wrong with `view` for this NLP, or empty: its ranges (S + 1
// entries each, from 0, nondecreasing, the rows up to m, the variables up
// to at most n), every Jacobian entry (structure rows and cols, nnz_jac
// each) of a stage-k row in stage k or k + 1 or global, and every Hessian
// entry (nnz_hess each; pass nullptr when the NLP has no Hessian) within
// adjacent stages or global, and for explicit dynamics: every block within
// its stage's rows, every stage k >= 1 at least num_states variables long,
// and a dynamics row of stage k touching stage k+1's state only in the
// entry of its own state variable (the identity; its value is the
// conformance test's to check). The message names the first offending
// range, row or entry.
std::string CheckStageView(const StageView& view, const NlpDims& dims,
                           const int* jac_rows, const int* jac_cols,
                           const int* hess_rows, const int* hess_cols);

// Gives `nlp` its stage view. var_stage[j] is the stage of variable j (n
// entries), or -1 for a global variable; stages must be nondecreasing over
// the variables, with every global variable after the last stage's. Each
// constraint row goes to the lowest stage among the variables it touches
// (the last stage if it touches only global ones); the returned NLP is
// `nlp` with its rows in stage order (stable: within a stage, in `nlp`'s
// order) and Stages() true. Throws std::invalid_argument if var_stage does
// not fit, naming the variable. The wrapper forwards every call; its
// evaluations allocate nothing (two buffers of m entries, made here).
//
// Explicit dynamics (StageView): num_states > 0 declares them, with
// dynamics_rows[k] the first of stage k's dynamics rows in `nlp`'s row
// order (S - 1 entries; `nlp` implements EvalDynamics). Throws if a block
// does not land in stage k or not contiguous.
std::unique_ptr<TranscribedNlp> WithStages(
    std::unique_ptr<TranscribedNlp> nlp, const std::vector<int>& var_stage,
    int num_states = 0, const std::vector<int>& dynamics_rows = {});

// The var_stage of the common layout: `points` blocks of `width` variables
// each, point after point, `points_per_stage` consecutive points per stage
// (the last stage may hold fewer), then `globals` global variables.
std::vector<int> PointMajorStages(int points, int width, int points_per_stage,
                                  int globals);

}  // namespace trajbench

#endif  // TRAJBENCH_STAGE_VIEW_H_
