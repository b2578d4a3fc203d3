// sdfdisplace: the command-line program. Exit codes: 0 success, 1 render
// failure, 2 bad arguments or unreadable input.
#include <iostream>
#include <stdexcept>

#include "app/commands.h"
#include "host/render.h"
#include "scene/gltf_loader.h"

int main(int argc, char** argv) {
  CLI::App app{"SDF Displace: ray traced triangle meshes with procedural displacement added at trace time"};
  app.require_subcommand(1);
  std::function<int()> action;
  sdf::register_render_command(app, action);
  sdf::register_bench_command(app, action);
  sdf::register_scaling_command(app, action);
  sdf::register_assemble_command(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    return action ? action() : 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const sdf::SceneError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
