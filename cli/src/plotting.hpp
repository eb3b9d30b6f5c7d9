// Runs the project's matplotlib scripts (Debian's python3-matplotlib).
#pragma once

#include <string>
#include <vector>

namespace galvaplan::cli {

/// Runs `script` (a file name in the project's scripts, e.g. "plot_figure.py") with `args`.
/// The script is looked up in $GALVAPLAN_SCRIPTS_DIR, then <executable>/../share/galvaplan,
/// then the source tree's scripts/; the interpreter is $GALVAPLAN_PYTHON, else /usr/bin/python3
/// (where Debian's matplotlib lives), else python3. Throws std::runtime_error with the script's
/// error output when it fails.
void RunPlotScript(const std::string& script, const std::vector<std::string>& args);

}  // namespace galvaplan::cli
