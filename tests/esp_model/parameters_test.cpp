// Derived constants against the values tabulated in docs/plant.md section 2 (computed there
// independently), and the parameter validator.
#include "srmpc/esp_model/parameters.h"

#include <cmath>

#include <gtest/gtest.h>

namespace srmpc::esp {
namespace {

void ExpectRel(double actual, double expected, double rel) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected)) << "expected " << expected;
}

TEST(EspParameters, DerivedConstantsMatchSpecTable) {
  const DerivedConstants d = Derive(Parameters());
  ExpectRel(d.V1, 0.353523421, 1e-8);
  ExpectRel(d.V2, 0.100285528, 1e-8);
  ExpectRel(d.l_bar, 16.0, 1e-15);
  ExpectRel(d.r_bar, 0.0585703125, 1e-12);
  ExpectRel(d.A_bar, 0.0107771755, 1e-8);
  ExpectRel(d.rho_bar, 836.8898, 1e-14);
  ExpectRel(d.M, 1.242462536e6, 1e-8);
  ExpectRel(d.Q_v, 6.812174790, 1e-8);
  ExpectRel(d.Cq, 0.964528195673505, 1e-12);
  ExpectRel(d.CH, 0.967594151368483, 1e-12);
  // docs/plant.md section 3 remark: laminar friction F = 3.5271e5 q_m.
  ExpectRel(d.laminar_friction, 3.5271e5, 1e-4);
}

TEST(EspParameters, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(Parameters().IsValid(&error)) << error;
}

TEST(EspParameters, InvalidFieldsAreNamed) {
  std::string error;
  Parameters p;
  p.rho = -1;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("rho"), std::string::npos) << error;

  p = Parameters();
  p.beta = std::nan("");
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("beta"), std::string::npos) << error;

  p = Parameters();
  p.h_p = 40;  // pump below the bottom hole
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("h_r"), std::string::npos) << error;

  p = Parameters();
  p.q0_min = p.q0_max;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("q0_min"), std::string::npos) << error;

  p = Parameters();
  p.mu = 5.0;  // so viscous that the correction factors go negative
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("Cq"), std::string::npos) << error;
}

}  // namespace
}  // namespace srmpc::esp
