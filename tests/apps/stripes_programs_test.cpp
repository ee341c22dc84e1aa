// civnav-sim's stripes stream -> stripe-to-scan (the shipped config, both paths) -> civnav-eval's
// stripe scoring, end to end through file:// logs; the shipped scenario runs; the truth's
// messages on GT_STRIPE_CENTRES / GT_STRIPE_REFLECTIONS; a bad scenario key stops civnav-sim.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include <civnav/image_t.hpp>
#include <civnav/range_profile_t.hpp>

#include "apps_test_util.h"
#include "civnav/core/csv.h"
#include "log_events.h"

namespace {

using civnav::apps_test::Dir;
using civnav::apps_test::ReadEvents;
using civnav::apps_test::ReadText;
using civnav::apps_test::RunCmd;
using civnav::apps_test::WriteText;

std::string Source(const std::string& rel) { return std::string(CIVNAV_SOURCE_DIR) + "/" + rel; }
const char* const kPlane = "0,0.93969262,-0.34202014,0.1";

// A short scenario: one room, three frames, stripe sigma 1 px, the target's amplitude and noise.
std::string Scenario(const std::string& extra = "") {
  return "[scenario]\nstream = stripes\nseed = 5\nrooms = 1\nframes_per_room = 3\n" + extra +
         "[camera]\nfile = " + Source("config/stripes_sim_camera.yaml") +
         "\n[laser]\nplane = " + kPlane +
         "\n[image]\namplitude = 204\nstripe_sigma_px = 1\nnoise_sigma = 5.1\nmax_range_m = "
         "4.9\n";
}

std::string Stripe(const std::string& config, const std::string& in, const std::string& out) {
  return std::string(STRIPE_EXE) + " --config " + config + " --camera " +
         Source("config/stripes_sim_camera.yaml") + " --laser-plane " + kPlane + " --in 'file://" +
         in + "?speed=0' --out 'file://" + out + "?mode=w'";
}

std::map<std::string, std::string> SummaryRow(const std::string& path) {
  std::ifstream f(path);
  std::string header, row;
  std::getline(f, header);
  std::getline(f, row);
  std::map<std::string, std::string> out;
  std::stringstream h(header), r(row);
  std::string k, v;
  while (std::getline(h, k, ',') && std::getline(r, v, ',')) out[k] = v;
  return out;
}

TEST(StripesPrograms, SimToStripeToScanToEval) {
  Dir d("stripes_chain");
  WriteText(d / "scen.ini", Scenario());
  std::string out;
  ASSERT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + d / "scen.ini" + " --out 'file://" +
                       d / "sim.lcmlog" + "?mode=w'",
                   &out),
            0)
      << out;
  // The log: per frame an image, the true centres and the reflections, at one utime.
  int images = 0, centres = 0, refl = 0, reflection_columns = 0;
  for (const auto& e : ReadEvents(d / "sim.lcmlog")) {
    if (e.channel == "CIVNAV_STRIPE_IMAGES") {
      civnav::image_t m;
      ASSERT_EQ(m.decode(e.data.data(), 0, static_cast<int>(e.data.size())),
                static_cast<int>(e.data.size()));
      EXPECT_EQ(m.width, 640);
      EXPECT_EQ(m.height, 480);
      EXPECT_EQ(int{m.pixel_format}, int{civnav::image_t::PIXEL_GRAY8});
      ++images;
    } else if (e.channel == "GT_STRIPE_CENTRES" || e.channel == "GT_STRIPE_REFLECTIONS") {
      civnav::range_profile_t m;
      ASSERT_EQ(m.decode(e.data.data(), 0, static_cast<int>(e.data.size())),
                static_cast<int>(e.data.size()));
      EXPECT_EQ(m.columns, 640);
      if (e.channel == "GT_STRIPE_CENTRES") {
        ++centres;
        EXPECT_GT(m.n_points, 500);
        for (const auto& p : m.points) {
          ASSERT_TRUE(std::isfinite(p.v_px) && p.v_px >= 0 && p.v_px <= 479);
          EXPECT_EQ(p.u_px, p.column);
          EXPECT_GT(p.resolution_m, 0);
          EXPECT_NEAR(p.peak_contrast, 204, 1e-3);
          EXPECT_NEAR(p.width_px, 2.3548, 1e-3);
          EXPECT_NEAR(p.quality * 255, 5.1, 1e-4);
        }
      } else {
        ++refl;
        reflection_columns += m.n_points;
      }
    }
  }
  EXPECT_EQ(images, 3);
  EXPECT_EQ(centres, 3);
  EXPECT_EQ(refl, 3);
  EXPECT_NEAR(reflection_columns, 0.2 * 3 * 640, 80);

  // Both paths of the shipped config.
  ASSERT_EQ(RunCmd(Stripe(Source("config/stripe_to_scan.ini"), d / "sim.lcmlog", d / "fast.lcmlog"),
                   &out),
            0)
      << out;
  std::ofstream(d / "reference.ini")
      << ReadText(Source("config/stripe_to_scan.ini")) << "\n";  // a copy, path changed below
  std::string ref = ReadText(d / "reference.ini");
  const auto at = ref.find("path = fast");
  ASSERT_NE(at, std::string::npos);
  ref.replace(at, 11, "path = reference");
  WriteText(d / "reference.ini", ref);
  ASSERT_EQ(RunCmd(Stripe(d / "reference.ini", d / "sim.lcmlog", d / "ref.lcmlog"), &out), 0)
      << out;
  ASSERT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + d / "sim.lcmlog" + " --run " +
                       d / "fast.lcmlog" + " --reference " + d / "ref.lcmlog" + " --results " +
                       d / "eval",
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("civnav-eval: stripes: 3 frames"), std::string::npos) << out;
  auto s = SummaryRow(d / "eval/stripes_summary.csv");
  ASSERT_EQ(s["frames"], "3");
  const double rms = std::stod(s["clean_rms_px"]), crb = std::stod(s["crb_px"]);
  EXPECT_NEAR(crb, 0.0283, 0.0005);  // the bound at sigma 1 px
  EXPECT_LT(rms / crb, 1.6);         // 1.25 over the 60 frames of the bench
  EXPECT_GT(rms / crb, 0.8);
  EXPECT_GE(std::stod(s["reflection_right"]) / std::stod(s["reflection_columns"]), 0.98);
  EXPECT_GT(std::stod(s["coverage"]), 0.98);
  EXPECT_LT(std::stod(s["two_path_rms_px"]), 0.15);
  EXPECT_GT(std::stoi(s["two_path_same"]), 1000);
  const std::string md = ReadText(d / "eval/report.md");
  EXPECT_NE(md.find("Cramer-Rao"), std::string::npos);
  EXPECT_NE(md.find("| r(k) (mm/px) |"), std::string::npos);
  EXPECT_TRUE(std::ifstream(d / "eval/stripes_error_resolution.png").good());
  EXPECT_TRUE(std::ifstream(d / "eval/stripes_resolution.csv").good());

  // Scored against a run with no profiles: nothing covered, no crash.
  ASSERT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + d / "sim.lcmlog" + " --run " +
                       d / "sim.lcmlog" + " --results " + d / "eval0",
                   &out),
            0)
      << out;
  s = SummaryRow(d / "eval0/stripes_summary.csv");
  EXPECT_EQ(s["detections"], "0");
  EXPECT_EQ(std::stod(s["coverage"]), 0);
}

TEST(StripesPrograms, ShippedScenarioRunsAndBadKeysStop) {
  Dir d("stripes_scen");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + Source("config/stripes_sim_scenario.ini") +
                       " --seed 3 --out 'file://" + d / "sim.lcmlog" + "?mode=w'",
                   &out),
            0)
      << out;
  int images = 0;
  for (const auto& e : ReadEvents(d / "sim.lcmlog")) images += e.channel == "CIVNAV_STRIPE_IMAGES";
  EXPECT_EQ(images, 10);
  WriteText(d / "bad.ini", Scenario("frames = 3\n"));
  EXPECT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + d / "bad.ini" + " --out 'file://" +
                       d / "b.lcmlog" + "?mode=w'",
                   &out),
            2);
  EXPECT_NE(out.find("frames"), std::string::npos) << out;
  WriteText(d / "bad2.ini",
            "[scenario]\nstream = stripes\n[camera]\nfile = /nonexistent.yaml\n"
            "[laser]\nplane = 0,1,0,0.1\n");
  EXPECT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + d / "bad2.ini" + " --out 'file://" +
                       d / "b.lcmlog" + "?mode=w'",
                   &out),
            2);
  EXPECT_NE(out.find("camera"), std::string::npos) << out;
}

}  // namespace
