// `sdfdisplace assemble`: region renders (EXR tiles) merged into one frame.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "io/tile_assemble.h"

namespace sdf {

namespace {
struct AssembleOptions {
  std::vector<std::string> tiles;
  std::string out;
};
}  // namespace

void register_assemble_command(CLI::App& app, std::function<int()>& action) {
  auto o = std::make_shared<AssembleOptions>();
  CLI::App* cmd = app.add_subcommand(
      "assemble",
      "Merge EXR tiles rendered with --region into the full frame (data windows pasted into the shared display "
      "window; later tiles win where they overlap; uncovered pixels are 0)");
  cmd->add_option("tiles", o->tiles, "Tile images (.exr)")->required();
  cmd->add_option("--out,-o", o->out, "Output image (.exr)")->required();
  cmd->callback([o, &action] {
    action = [o] {
      assemble_tiles(o->tiles, o->out);
      std::printf("%s: %zu tiles assembled\n", o->out.c_str(), o->tiles.size());
      return 0;
    };
  });
}

}  // namespace sdf
