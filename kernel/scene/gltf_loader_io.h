// The glTF loader's contact with bytes and files (internal to the loader):
// the GLB container check, the external-reference policy, the file-system
// callbacks handed to tinygltf and the image decoder.
#pragma once
#include <tiny_gltf.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sdf {
namespace gltf_io {

// Largest scene or external file read (tinygltf takes 32-bit lengths).
constexpr size_t kMaxFileBytes = size_t(1) << 31;
// Largest texture accepted, per side and in pixels (a decoded RGBA float
// texture of kMaxTexturePixels is 1 GiB). Larger images are refused with a
// warning before they are decoded; the material falls back to its factors.
constexpr int kMaxTextureSide = 16384;
constexpr uint64_t kMaxTexturePixels = uint64_t(8192) * 8192;

// One printable line of at most ~400 characters (tinygltf's messages can span
// lines and quote raw bytes of a garbage file).
std::string one_line(const std::string& s);

// Checks the GLB container (header, chunk lengths and types, alignment) more
// strictly than tinygltf does. Returns "" when it is sound and sets
// *glb_length to the container's declared length; else what is wrong.
std::string check_glb_layout(const uint8_t* data, size_t size, size_t* glb_length);

// Why an external URI (after %-decoding) is refused, or "" when it is a plain
// relative path with no "..", no URL scheme and nothing that looks like shell
// syntax. Purely lexical; the file system is checked by the callbacks.
std::string uri_refusal(const std::string& uri);

// What the file-system callbacks may read, and what they refused.
struct ExternalAccess {
  std::string base_dir;  // the asset's folder, no trailing '/'; "" = no external files
  std::vector<std::string> refusals;  // "'<uri>' refused: <why>", once per uri
  std::vector<std::string> image_warnings;  // from the image decoder
};

// tinygltf file-system callbacks: no path expansion ever; FileExists and
// ReadWholeFile accept only paths that uri_refusal accepts and whose canonical
// form stays inside the canonical base_dir (no symbolic-link escapes), and
// read at most kMaxFileBytes.
tinygltf::FsCallbacks fs_callbacks(ExternalAccess* access);

// tinygltf image callback (user pointer: ExternalAccess*): decodes PNG / JPEG
// through OpenImageIO after checking their structure (image_check.h) and the
// size against the limits above. A
// refused or undecodable image is left empty (the loader then warns and uses
// the material's factors), never a load failure.
bool load_image(tinygltf::Image* image, const int image_idx, std::string* err, std::string* warn, int req_width,
                int req_height, const unsigned char* bytes, int size, void* user);

// Decodes the images stored in bufferViews (load_image defers them), after
// checking each view lies inside its buffer; a view that does not is a
// warning and the image stays empty.
void decode_view_images(tinygltf::Model& model, ExternalAccess* access);

}  // namespace gltf_io
}  // namespace sdf
