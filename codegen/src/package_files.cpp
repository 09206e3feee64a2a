// The set-point zone schedule of RNMPC_MZ and the package's build and README files.
#include <cmath>
#include <sstream>

#include "emit.h"
#include "srmpc/common/format.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::codegen {
namespace {

// The flow grid of the zone boundaries [m3/h]: the set-points of the scenarios lie at 1.2-3.5.
constexpr double kZoneQ0 = 0.02, kZoneDq = 0.005;
constexpr int kZonePoints = 1197;  // up to 6.0 m3/h

std::string Num(double v) {
  std::string s = FormatNumber(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return std::signbit(v) ? "(" + s + ")" : s;
}

// The head at which the steady-state frequency of a set-point with flow q [m3/h] is the zone
// split (45 Hz): H(45 Hz, q) of the pump curve (esp::SolveInverse's f is the root of
// H(f, q) = H*, increasing in f, so f >= 45 exactly when H* >= this head). Below the lowest
// frequency of the root's bracket every set-point counts as high-frequency.
double FrequencySplitHead(const esp::Model& model, double qc_m3h) {
  const double q = qc_m3h / 3600.0;
  const auto& p = model.params();
  const double f_lo = p.f0 * q / (model.derived().Cq * p.wear * model.HeadCurveTurningPoint());
  if (f_lo >= esp::kZoneFSplit) return -1e9;
  return model.Head(esp::kZoneFSplit, q);
}

// The head under which the steady-state choke opening of a set-point with flow q is at least the
// zone split (Zc = 0.30): SolveInverse's Zc = q / (k_c sqrt(p_c - p_m)) with
// p_c = p_r - q / IP - rho g (h_r - h_c) + rho g H - F(q), nominal disturbances.
double ChokeSplitHead(const esp::Model& model, double qc_m3h) {
  const double q = qc_m3h / 3600.0;
  const auto& p = model.params();
  const double root = q / (esp::kZoneZcSplit * p.k_c);
  const double pc = esp::kNominalPm + root * root;
  return (pc - esp::kNominalPr + q / p.IP + model.HydrostaticPressure() + model.Friction(q)) /
         model.rho_g();
}

void EmitTable(const char* name, const esp::Model& model, double (*head)(const esp::Model&, double),
               std::ostream& out) {
  out << "static const double " << name << "[" << kZonePoints << "] = {\n";
  for (int i = 0; i < kZonePoints; ++i) {
    out << (i % 4 == 0 ? "    " : " ") << Num(head(model, kZoneQ0 + kZoneDq * i)) << ",";
    if (i % 4 == 3 || i + 1 == kZonePoints) out << "\n";
  }
  out << "};\n";
}

const char* kZoneFunction =
    R"(/* The zone of the set-point's steady-state inputs (esp::ClassifyZone of esp::SolveInverse at
 * the nominal disturbances, docs/plant.md section 6): both zone splits are curves H(q) in the
 * output plane, tabulated above and interpolated linearly. */
int srmpc_setpoint_zone(double H_m, double qc_m3h) {
  const double t = (qc_m3h - SRMPC_ZONE_Q0) / SRMPC_ZONE_DQ;
  int i, high_f, wide_open;
  double w, hf, hz;
  if (!(H_m > 0) || !(qc_m3h > 0) || !isfinite(H_m) || !isfinite(qc_m3h)) return 0;
  if (t <= 0) {
    i = 0;
    w = 0.0;
  } else if (t >= SRMPC_ZONE_POINTS - 1) {
    i = SRMPC_ZONE_POINTS - 2;
    w = 1.0;
  } else {
    i = (int)t;
    w = t - i;
  }
  hf = srmpc_zone_f_split[i] + w * (srmpc_zone_f_split[i + 1] - srmpc_zone_f_split[i]);
  hz = srmpc_zone_zc_split[i] + w * (srmpc_zone_zc_split[i + 1] - srmpc_zone_zc_split[i]);
  high_f = H_m >= hf;
  wide_open = H_m <= hz;
  if (high_f) return wide_open ? 2 : 1;
  return wide_open ? 3 : 4;
}
)";

}  // namespace

void EmitZoneSchedule(const EmitInput& in, std::ostream& out) {
  bool scheduled = false;
  for (const auto& c : in.choices) scheduled = scheduled || c.zone > 0;
  if (!scheduled) {
    out << "/* No zone schedule: this controller keeps its nominal model. */\n"
        << "int srmpc_setpoint_zone(double H_m, double qc_m3h) {\n"
        << "  (void)H_m;\n  (void)qc_m3h;\n  return 0;\n}\n";
    return;
  }
  out << "#define SRMPC_ZONE_Q0 " << Num(kZoneQ0) << "\n#define SRMPC_ZONE_DQ " << Num(kZoneDq)
      << "\n#define SRMPC_ZONE_POINTS " << kZonePoints << "\n";
  out << "/* H [m] of the 45 Hz split and of the Zc = 0.30 split at q = Q0 + i DQ [m3/h] */\n";
  EmitTable("srmpc_zone_f_split", in.plant_model, FrequencySplitHead, out);
  EmitTable("srmpc_zone_zc_split", in.plant_model, ChokeSplitHead, out);
  out << "\n" << kZoneFunction;
}

std::string PackageCMake() {
  return R"(# The generated embedded controller (srmpc codegen): a static library of strict C99 that
# links against libm only. Build it for a target with that target's toolchain file.
cmake_minimum_required(VERSION 3.13)
project(srmpc_controller LANGUAGES C)
add_library(srmpc_controller STATIC srmpc_models.c srmpc_qp.c srmpc_runtime.c)
set_target_properties(srmpc_controller PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                                  C_EXTENSIONS OFF)
target_include_directories(srmpc_controller PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(srmpc_controller PRIVATE -pedantic -Wall -Wextra -ffp-contract=off)
endif()
find_library(SRMPC_LIBM m)
if(SRMPC_LIBM)
  target_link_libraries(srmpc_controller PUBLIC ${SRMPC_LIBM})
endif()
)";
}

std::string PackageReadme(const EmitInput& in) {
  std::ostringstream o;
  o << "# srmpc embedded controller: " << rnmpc::ToString(in.options.controller.kind) << "\n\n"
    << "Generated by `srmpc codegen` (see the srmpc documentation, docs/codegen.md). Strict C99, "
       "no dynamic memory, no stdio, no threads; links against libm only.\n\n"
    << "Models (in order; cost-only models enter the cost while they are the nominal one):\n\n";
  for (const auto& c : in.choices) {
    o << "* `" << c.pair << "`" << (c.zone ? " (zone " + std::to_string(c.zone) + ")" : "")
      << (c.constrained ? "" : ", cost only") << "\n";
  }
  o << "\nAPI (`srmpc_controller.h`):\n\n```c\n"
    << "srmpc_ctrl c;  /* fixed size: sizeof(srmpc_ctrl) bytes, e.g. static storage */\n"
    << "srmpc_ctrl_init(&c, u0, y0);                 /* plant at rest */\n"
    << "srmpc_ctrl_set_applied(&c, u_applied);       /* optional: measured applied input */\n"
    << "int code = srmpc_ctrl_step(&c, y_meas, y_sp, &SRMPC_ENVELOPE_TIGHT, u_out);\n"
    << "```\n\n"
    << "y = {H [m], q_c [m3/h]}, u = {f [Hz], Zc [-]}, one step per 30 s sample. `code` is 0 when "
       "the SQP converged; the positive codes are listed in `srmpc_controller.h`.\n\n"
    << "Build: `cmake -S . -B build && cmake --build build` (or compile the three `.c` files "
       "with `-std=c99` and link `-lm`). Compile with `-ffp-contract=off` (no fused "
       "multiply-add) to reproduce the library's moves to round-off.\n";
  return o.str();
}

}  // namespace srmpc::codegen
