// stripe-to-scan: camera images of a line-laser stripe -> 2D range profiles [x_p z_p r] with the
// range resolution of every point (section 2.1 of the paper; libs/structured_light).
#include "stripe_node.h"

int main(int argc, char** argv) {
  const civnav::runtime::ProgramSpec spec{
      "stripe-to-scan",
      "Turns each camera image of a line-laser stripe into a range profile: one stripe centre per\n"
      "image column (sub-pixel, on the raw image), undistorted, triangulated on the laser plane,\n"
      "with the range resolution r (metres per pixel of stripe shift) and the quality of every\n"
      "point. Images: GRAY8, RGB8, BGR8, JPEG or PNG image_t (the laser's colour from [detector]\n"
      "colour: a channel or a colour difference such as red-green). An image of another size than\n"
      "the calibration's, in another format, or that does not decode is rejected with its reason;\n"
      "a frame without a stripe gives an empty profile (counted); saturated stripe peaks are\n"
      "flagged; a pixel where the distortion model folds never gives a point.\n"
      "The camera and the laser plane come from the config ([camera] file, [laser] plane) or from\n"
      "--camera and --laser-plane, which override those keys. A relative [camera] file in the\n"
      "config is taken from the config file's folder; a relative --camera from the working "
      "folder.\n"
      "[detector] path = fast (default) | reference chooses the per-column path on the raw image or\n"
      "the paper's on the whole undistorted image.\n"
      "With --results DIR: profiles.csv, coverage.csv, stripe_<k>_<image>.png (the first frames\n"
      "with the stripe drawn), profiles.png, and with --ply true points.ply (camera-frame points).",
      {{"images", "CIVNAV_STRIPE_IMAGES", "in: image_t of the stripe camera"},
       {"profiles", "CIVNAV_RANGE_PROFILES", "out: range_profile_t, one per image"}},
      true,
      {{"--camera", "FILE|K_FILE,D_FILE",
        "camera calibration: OpenCV FileStorage YAML/XML, ROS camera_info YAML, or a numpy-text K "
        "(3x3) and distortion (1xN) pair",
        "camera", "file"},
       {"--laser-plane", "A,B,C,D",
        "laser plane A x + B y + C z + D = 0 in the camera frame (x right, y down, z forward), "
        "METRES, any scale or sign (e.g. 0.003,1,-0.018,-2.65e-02); a tool that writes "
        "A x + B y + C z = D must be given -D, one in millimetres D/1000",
        "laser", "plane"},
       {"--ply", "true|false",
        "also write DIR/points.ply, the camera-frame points of every profile (needs --results)",
        "results", "ply"}}};
  return civnav::runtime::Main(
      argc, argv, spec, [](const civnav::Config& config, const civnav::runtime::Options& options) {
        return std::make_unique<civnav::apps::StripeNode>(config, options);
      });
}
