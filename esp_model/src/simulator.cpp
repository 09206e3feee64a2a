#include "srmpc/esp_model/simulator.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "srmpc/common/error.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/validation.h"

namespace srmpc::esp {

bool SimulatorOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(rtol) && rtol > 0 && rtol <= 1e-2)) {
    std::ostringstream s;
    s << "simulator.rtol: must be in (0, 1e-2] (got " << rtol << ")";
    return Fail(error, s.str());
  }
  for (const double a : atol) {
    if (!(a > 0 && std::isfinite(a)))
      return Fail(error, "simulator.atol: must be finite and > 0 for every state");
  }
  if (max_steps <= 0) return Fail(error, "simulator.max_steps: must be > 0");
  if (!(std::isfinite(max_step_s) && max_step_s >= 0))
    return Fail(error, "simulator.max_step_s: must be >= 0");
  return true;
}

std::string StepSummary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"steps", double(steps)},
                          {"rhs_evaluations", double(rhs_evaluations)},
                          {"jacobian_evaluations", double(jacobian_evaluations)}});
}

const char* ToString(StepStatus status) {
  switch (status) {
    case StepStatus::kNotRun:
      return "not_run";
    case StepStatus::kSuccess:
      return "success";
    case StepStatus::kInvalidInput:
      return "invalid_input";
    case StepStatus::kIntegratorFailure:
      return "integrator_failure";
  }
  return "unknown";
}

// The CVODES objects live for the whole life of the Simulator; every interval only re-seeds
// them (CVodeReInit), so Advance allocates nothing.
struct Simulator::Impl {
  Model model;
  SimulatorOptions options;
  Inputs u;
  Disturbances d;
  std::string last_error;

  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  N_Vector abstol = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  void* cvode = nullptr;
  // Forward sensitivities, created on first use: columns 0-2 for x0, 3-4 for [f, Zc].
  static constexpr int kNumSens = kNumStates + 2;
  N_Vector* yS = nullptr;
  N_Vector* abstolS = nullptr;
  bool sens_initialized = false;

  Impl(const Model& m, const SimulatorOptions& o) : model(m), options(o) {}
  ~Impl() {
    if (yS) N_VDestroyVectorArray(yS, kNumSens);
    if (abstolS) N_VDestroyVectorArray(abstolS, kNumSens);
    if (cvode) CVodeFree(&cvode);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (abstol) N_VDestroy(abstol);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }

  static int Rhs(realtype, N_Vector yv, N_Vector ydot, void* data) {
    auto* self = static_cast<Impl*>(data);
    const double* yd = N_VGetArrayPointer(yv);
    const State x(yd[0], yd[1], yd[2]);
    const State dx = self->model.Rhs(x, self->u, self->d);
    double* out = N_VGetArrayPointer(ydot);
    for (int i = 0; i < kNumStates; ++i) {
      if (!std::isfinite(dx[i])) return 1;  // recoverable: CVODES retries with a smaller step
      out[i] = dx[i];
    }
    return 0;
  }

  static int Jac(realtype, N_Vector yv, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector,
                 N_Vector) {
    auto* self = static_cast<Impl*>(data);
    const double* yd = N_VGetArrayPointer(yv);
    const StateJacobian jac = self->model.Jacobian(State(yd[0], yd[1], yd[2]), self->u, self->d);
    for (int i = 0; i < kNumStates; ++i) {
      for (int j = 0; j < kNumStates; ++j) SM_ELEMENT_D(J, i, j) = jac(i, j);
    }
    return 0;
  }

  static int SensRhs(int ns, realtype, N_Vector yv, N_Vector, N_Vector* ySv, N_Vector* ySdot,
                     void* data, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(data);
    const double* yd = N_VGetArrayPointer(yv);
    const State x(yd[0], yd[1], yd[2]);
    const StateJacobian J = self->model.Jacobian(x, self->u, self->d);
    const InputJacobian B = self->model.InputSensitivity(x, self->u, self->d);
    for (int j = 0; j < ns; ++j) {
      const double* sj = N_VGetArrayPointer(ySv[j]);
      double* out = N_VGetArrayPointer(ySdot[j]);
      const State ds = J * State(sj[0], sj[1], sj[2]);
      for (int i = 0; i < kNumStates; ++i) {
        out[i] = ds[i] + (j >= kNumStates ? B(i, j - kNumStates) : 0.0);
        if (!std::isfinite(out[i])) return 1;
      }
    }
    return 0;
  }

  // Seeds the sensitivities (identity for x0, zero for the inputs) and (re)starts them.
  int StartSensitivities() {
    if (!yS) {
      yS = N_VCloneVectorArray(kNumSens, y);
      abstolS = N_VCloneVectorArray(kNumSens, y);
      // Absolute tolerance of d x_i / d p_j: the state's own tolerance over a typical size of
      // p_j (10 m, 1 bar, 1 m3/h, 1 Hz, 0.01 of opening).
      const double scale[kNumSens] = {10.0, 1e5, 1.0 / 3600, 1.0, 0.01};
      for (int j = 0; j < kNumSens; ++j) {
        for (int i = 0; i < kNumStates; ++i) NV_Ith_S(abstolS[j], i) = options.atol[i] / scale[j];
      }
    }
    for (int j = 0; j < kNumSens; ++j) {
      for (int i = 0; i < kNumStates; ++i) NV_Ith_S(yS[j], i) = (i == j) ? 1.0 : 0.0;
    }
    int flag;
    if (!sens_initialized) {
      flag = CVodeSensInit(cvode, kNumSens, CV_STAGGERED, &Impl::SensRhs, yS);
      if (flag >= 0) flag = CVodeSensSVtolerances(cvode, options.rtol, abstolS);
      if (flag >= 0) flag = CVodeSetSensErrCon(cvode, SUNTRUE);
      sens_initialized = flag >= 0;
    } else {
      flag = CVodeSensReInit(cvode, CV_STAGGERED, yS);
    }
    return flag;
  }

  static void ErrHandler(int, const char* module, const char* function, char* msg, void* data) {
    auto* self = static_cast<Impl*>(data);
    self->last_error = std::string(module) + "/" + function + ": " + msg;
  }

  void Check(int flag, const char* what) {
    if (flag < 0) throw Error(std::string("CVODES setup failed in ") + what);
  }

  void Setup() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw Error("SUNContext_Create failed");
    y = N_VNew_Serial(kNumStates, ctx);
    abstol = N_VNew_Serial(kNumStates, ctx);
    for (int i = 0; i < kNumStates; ++i) {
      NV_Ith_S(y, i) = 1.0;
      NV_Ith_S(abstol, i) = options.atol[i];
    }
    cvode = CVodeCreate(CV_BDF, ctx);
    if (!cvode) throw Error("CVodeCreate failed");
    Check(CVodeInit(cvode, &Impl::Rhs, 0.0, y), "CVodeInit");
    Check(CVodeSetUserData(cvode, this), "CVodeSetUserData");
    Check(CVodeSetErrHandlerFn(cvode, &Impl::ErrHandler, this), "CVodeSetErrHandlerFn");
    Check(CVodeSVtolerances(cvode, options.rtol, abstol), "CVodeSVtolerances");
    A = SUNDenseMatrix(kNumStates, kNumStates, ctx);
    LS = SUNLinSol_Dense(y, A, ctx);
    Check(CVodeSetLinearSolver(cvode, LS, A), "CVodeSetLinearSolver");
    Check(CVodeSetJacFn(cvode, &Impl::Jac), "CVodeSetJacFn");
    Check(CVodeSetMaxNumSteps(cvode, options.max_steps), "CVodeSetMaxNumSteps");
    if (options.max_step_s > 0) Check(CVodeSetMaxStep(cvode, options.max_step_s), "MaxStep");
  }

  bool Run(State* x, const Inputs& uu, const Disturbances& dd, double dt, int n_points,
           const std::function<void(double, const State&)>* observer, StepSummary* summary,
           StepSensitivity* sensitivity = nullptr) {
    StepSummary local;
    StepSummary& s = summary ? *summary : local;
    s = StepSummary();
    std::string error;
    if (!ValidateInputs(uu, dd, &error)) {
      s.status = StepStatus::kInvalidInput;
      s.message = error;
      return false;
    }
    if (!(std::isfinite(dt) && dt > 0) || !x->allFinite() || n_points < 1) {
      s.status = StepStatus::kInvalidInput;
      s.message = "the interval must be > 0 and the state finite";
      return false;
    }
    u = uu;
    d = dd;
    last_error.clear();
    for (int i = 0; i < kNumStates; ++i) NV_Ith_S(y, i) = (*x)[i];
    int flag = CVodeReInit(cvode, 0.0, y);
    if (flag >= 0 && sensitivity) {
      flag = StartSensitivities();
    } else if (flag >= 0 && sens_initialized) {
      flag = CVodeSensToggleOff(cvode);
    }
    if (flag >= 0) flag = CVodeSetStopTime(cvode, dt);
    realtype t = 0;
    for (int k = 1; k <= n_points && flag >= 0; ++k) {
      const double tout = k == n_points ? dt : dt * k / n_points;
      flag = CVode(cvode, tout, y, &t, CV_NORMAL);
      if (flag >= 0 && observer) {
        (*observer)(tout, State(NV_Ith_S(y, 0), NV_Ith_S(y, 1), NV_Ith_S(y, 2)));
      }
    }
    CVodeGetNumSteps(cvode, &s.steps);
    CVodeGetNumRhsEvals(cvode, &s.rhs_evaluations);
    CVodeGetNumJacEvals(cvode, &s.jacobian_evaluations);
    if (flag < 0) {
      s.status = StepStatus::kIntegratorFailure;
      // CVodeGetReturnFlagName returns a malloc'ed string that the caller owns.
      char* name = CVodeGetReturnFlagName(flag);
      s.message = "CVODES flag " + std::to_string(flag) + " (" + (name ? name : "?") + ")" +
                  (last_error.empty() ? "" : ": " + last_error);
      std::free(name);
      return false;
    }
    if (sensitivity) {
      flag = CVodeGetSens(cvode, &t, yS);
      if (flag < 0) {
        s.status = StepStatus::kIntegratorFailure;
        s.message = "CVodeGetSens failed";
        return false;
      }
      for (int j = 0; j < kNumSens; ++j) {
        for (int i = 0; i < kNumStates; ++i) {
          if (j < kNumStates) {
            sensitivity->dx_dx0(i, j) = NV_Ith_S(yS[j], i);
          } else {
            sensitivity->dx_du(i, j - kNumStates) = NV_Ith_S(yS[j], i);
          }
        }
      }
    }
    *x = State(NV_Ith_S(y, 0), NV_Ith_S(y, 1), NV_Ith_S(y, 2));
    s.status = StepStatus::kSuccess;
    s.message = "success";
    return true;
  }
};

Simulator::Simulator(const Model& model, const SimulatorOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  impl_ = std::make_unique<Impl>(model, options);
  impl_->Setup();
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

const Model& Simulator::model() const { return impl_->model; }
const SimulatorOptions& Simulator::options() const { return impl_->options; }

bool Simulator::Advance(const Inputs& u, const Disturbances& d, double dt_s, State* x,
                        StepSummary* summary) {
  return impl_->Run(x, u, d, dt_s, 1, nullptr, summary);
}

bool Simulator::AdvanceWithSensitivities(const Inputs& u, const Disturbances& d, double dt_s,
                                         State* x, StepSensitivity* sensitivity,
                                         StepSummary* summary) {
  StepSensitivity local;
  return impl_->Run(x, u, d, dt_s, 1, nullptr, summary, sensitivity ? sensitivity : &local);
}

bool Simulator::AdvanceObserved(const Inputs& u, const Disturbances& d, double dt_s, int n_points,
                                const std::function<void(double, const State&)>& observer, State* x,
                                StepSummary* summary) {
  return impl_->Run(x, u, d, dt_s, n_points, &observer, summary);
}

}  // namespace srmpc::esp
