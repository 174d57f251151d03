// amrvr info DATASET [--json] [--scan]: what a data set holds, from its structure alone unless
// --scan asks to read every grid; for a sequence, its steps (io/series.hpp).
#include "commands.hpp"

#include "amr/summary.hpp"
#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/series.hpp"
#include "option_parsing.hpp"

#include <iostream>
#include <memory>

namespace amrvr::app {

void add_info_command(CLI::App& app) {
  struct Options {
    std::string dataset, format;
    bool json = false;
    bool scan = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "info", "Levels, grids, cells and field ranges of a plotfile (structure only unless --scan)");
  cmd->add_option("DATASET", opt->dataset, kDatasetHelp)->required();
  add_format_option(*cmd, opt->format);
  cmd->add_flag("--json", opt->json, "print the JSON summary (format_version 1, see summary.hpp)");
  cmd->add_flag("--scan", opt->scan, "read every grid: exact ranges and NaN/Inf counts");
  cmd->callback([opt] {
    if (io::names_series(opt->dataset)) {
      if (opt->scan) throw DataError("--scan: for one data set; name one step of the sequence");
      if (!opt->format.empty())
        throw DataError("--format: for one data set; each step of a sequence is detected");
      const io::Series s = io::open_series(opt->dataset);
      if (opt->json)
        std::cout << io::to_json(s).dump(2) << "\n";
      else
        std::cout << io::to_text(s);
      return;
    }
    const amr::Hierarchy h = io::open_dataset(dataset_spec(opt->dataset, opt->format));
    const amr::Summary s = amr::summarize(h, opt->scan);
    if (opt->json)
      std::cout << amr::to_json(s).dump(2) << "\n";
    else
      std::cout << amr::to_text(s);
  });
}

} // namespace amrvr::app
