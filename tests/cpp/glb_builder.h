// Builds GLB files in memory for the loader tests: a JSON document and a
// BIN chunk, both padded to 4 bytes, behind a GLB 2 header.
#pragma once
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace test_glb {

inline void put32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}

// `g` gets buffers = [{byteLength: bin size}] (padded) before it is written.
inline std::vector<uint8_t> make_glb(nlohmann::json g, std::vector<uint8_t> bin) {
  while (bin.size() % 4) bin.push_back(0);
  g["buffers"] = {{{"byteLength", bin.size()}}};
  std::string js = g.dump();
  while (js.size() % 4) js.push_back(' ');
  std::vector<uint8_t> out = {'g', 'l', 'T', 'F'};
  put32(out, 2);
  put32(out, uint32_t(12 + 8 + js.size() + 8 + bin.size()));
  put32(out, uint32_t(js.size()));
  put32(out, 0x4E4F534Au);  // "JSON"
  out.insert(out.end(), js.begin(), js.end());
  put32(out, uint32_t(bin.size()));
  put32(out, 0x004E4942u);  // "BIN\0"
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

}  // namespace test_glb
