#include "srmpc/esp_model/zones.h"

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::esp {
namespace {

TEST(EspZones, PaperTable) {
  EXPECT_EQ(ClassifyZone({50, 0.2}), 1);
  EXPECT_EQ(ClassifyZone({50, 0.4}), 2);
  EXPECT_EQ(ClassifyZone({35, 0.4}), 3);
  EXPECT_EQ(ClassifyZone({35, 0.2}), 4);
  // boundaries go to the higher f / larger Zc
  EXPECT_EQ(ClassifyZone({45, 0.2}), 1);
  EXPECT_EQ(ClassifyZone({44.999, 0.30}), 3);
  // outside the box: nearest zone
  EXPECT_EQ(ClassifyZone({29.7, 0.22}), 4);
  EXPECT_EQ(ClassifyZone({65, 0.9}), 2);
  for (int z = 1; z <= 4; ++z) {
    const InputBox b = ZoneBox(z);
    const Inputs centre{(b.f_min_Hz + b.f_max_Hz) / 2, (b.zc_min + b.zc_max) / 2};
    EXPECT_EQ(ClassifyZone(centre), z);
    EXPECT_TRUE(InputBox().Contains(centre));
  }
  EXPECT_THROW(ZoneBox(5), srmpc::Error);
}

}  // namespace
}  // namespace srmpc::esp
