#include "models/check.h"

#include <gtest/gtest.h>

#include <string>

namespace climb::models {
namespace {

TEST(RequireField, PassesAGoodValue) {
  EXPECT_NO_THROW(RequireField(true, "tem", "lambda", 2.0, "1 < lambda <= 20"));
}

TEST(RequireField, ThrowsAFieldErrorWithItsParts) {
  // the parts let a file reader point at the key; what() reads on its own
  try {
    RequireField(false, "mapping", "drift.rotation_per_metre", 1.5,
                 "0 <= rotation_per_metre <= 1 (rad/m)");
    FAIL() << "no FieldError";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.scope(), "mapping");
    EXPECT_EQ(e.field(), "drift.rotation_per_metre");
    EXPECT_EQ(e.value(), "1.5");
    EXPECT_EQ(e.rule(), "0 <= rotation_per_metre <= 1 (rad/m)");
    EXPECT_STREQ(e.what(),
                 "mapping.drift.rotation_per_metre = 1.5 is not allowed; "
                 "expected 0 <= rotation_per_metre <= 1 (rad/m)");
  }
}

TEST(RequireField, QuotesATextValueAndIsAnInvalidArgument) {
  try {
    RequireField(false, "sensor.noise", "model", std::string("kinect1"),
                 "'kinect2'");
    FAIL() << "no FieldError";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "sensor.noise.model = 'kinect1' is not allowed; expected "
                 "'kinect2'");
  }
}

}  // namespace
}  // namespace climb::models
