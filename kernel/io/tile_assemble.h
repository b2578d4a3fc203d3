// Merging region renders (EXR tiles with data windows, as write_image writes
// them) into one full-frame EXR.
#pragma once
#include <string>
#include <vector>

namespace sdf {

// Reads every tile with its data window and pastes it into the common
// display window, channel values copied bit for bit in their own formats
// (float, and prim_id's uint). Pixels no tile covers are 0 in every channel;
// where tiles overlap, later tiles win. The output's data window is the
// display window. Throws std::runtime_error naming the file for one that
// cannot be read, whose display window or channel names and formats differ
// from the first tile's, or whose data window leaves the display window;
// std::invalid_argument for no inputs.
void assemble_tiles(const std::vector<std::string>& tiles, const std::string& out);

}  // namespace sdf
