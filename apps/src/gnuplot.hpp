#pragma once
// Small gnuplot wrapper for `--plot DIR`: every figure is a script DIR/<stem>.gp plus its data
// files DIR/<stem>_<name>.dat (whitespace-separated columns), rendered to DIR/<stem>.png by
// running gnuplot (Debian gnuplot-nox) with posix_spawn. The files stay in DIR, so a user can
// edit the script and re-run `gnuplot <stem>.gp`. AHRS_GNUPLOT overrides the program name.
//
//   GnuplotFigure fig(dir, "norms", "Norm before and after");
//   const std::string raw = fig.data("raw", {t, norm});   // columns of equal length
//   fig.line("plot " + raw + " using 1:2 with lines title 'raw'");
//   fig.render();                                         // throws Error on failure
#include <filesystem>
#include <string>
#include <vector>

namespace ahrs::app {

class GnuplotFigure {
 public:
  // Creates `dir` if needed. The script starts with a pngcairo terminal of this size, the
  // output DIR/<stem>.png, a grid and the title.
  GnuplotFigure(const std::filesystem::path& dir, const std::string& stem, const std::string& title,
                int width_px = 900, int height_px = 650);

  // Writes the columns side by side to DIR/<stem>_<name>.dat and returns that path quoted for
  // the script ('...'). Columns must have equal length; NaN is written as NaN (gnuplot skips).
  std::string data(const std::string& name, const std::vector<std::vector<double>>& columns);
  // Appends one script line.
  void line(const std::string& text);
  // Writes DIR/<stem>.gp and runs gnuplot on it. Throws Error if gnuplot is missing, fails
  // (its first stderr line is in the message) or leaves no PNG.
  void render();

  std::filesystem::path png_path() const { return dir_ / (stem_ + ".png"); }
  std::filesystem::path script_path() const { return dir_ / (stem_ + ".gp"); }

 private:
  std::filesystem::path dir_;
  std::string stem_;
  std::string script_;
};

// Runs `gnuplot script` and waits; throws Error with a clear message if gnuplot cannot be run
// or exits with an error (stderr goes to <script>.log, its first line is quoted).
void run_gnuplot(const std::filesystem::path& script);

// True if a gnuplot program can be started (used to give the error before any fitting work).
bool gnuplot_available();

}  // namespace ahrs::app
