// Subcommands of the sdfdisplace program. Each registers its options and,
// when chosen, stores the action to run after parsing.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>

namespace sdf {

void register_render_command(CLI::App& app, std::function<int()>& action);
void register_bench_command(CLI::App& app, std::function<int()>& action);
void register_scaling_command(CLI::App& app, std::function<int()>& action);
void register_assemble_command(CLI::App& app, std::function<int()>& action);

}  // namespace sdf
