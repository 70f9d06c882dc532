#include "picture_metadata.hpp"

#include <cstring>
#include <map>

#include "charanim/core/error.hpp"

namespace charanim::detail {
namespace {

using Bytes = std::span<const std::uint8_t>;

std::uint32_t be16(const std::uint8_t* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }
std::uint32_t be32(const std::uint8_t* p) { return (be16(p) << 16) | be16(p + 2); }
std::uint32_t le16(const std::uint8_t* p) { return (std::uint32_t{p[1]} << 8) | p[0]; }
std::uint32_t le32(const std::uint8_t* p) { return (le16(p + 2) << 16) | le16(p); }

bool has_prefix(Bytes b, std::size_t pos, const char* prefix, std::size_t n) {
  return pos <= b.size() && b.size() - pos >= n && std::memcmp(b.data() + pos, prefix, n) == 0;
}

constexpr std::uint32_t kOrientationTag = 274;
constexpr std::uint32_t kIccTag = 34675;  // TIFF's InterColorProfile (ICC.1, annex B.4)

struct TiffEntry {
  std::uint32_t type = 0, count = 0, value = 0;
  std::size_t value_offset = 0;  // where the value (or its offset) sits in the structure
};

// The entries of a TIFF structure's first directory that are asked for (TIFF 6.0, section 2).
std::map<std::uint32_t, TiffEntry> first_directory(Bytes b,
                                                   std::initializer_list<std::uint32_t> tags) {
  std::map<std::uint32_t, TiffEntry> found;
  if (b.size() < 8) return found;
  const bool little = b[0] == 'I' && b[1] == 'I';
  if (!little && !(b[0] == 'M' && b[1] == 'M')) return found;
  const auto u16 = [&](std::size_t o) { return little ? le16(&b[o]) : be16(&b[o]); };
  const auto u32 = [&](std::size_t o) { return little ? le32(&b[o]) : be32(&b[o]); };
  const std::size_t ifd = u32(4);
  if (ifd > b.size() - 2) return found;
  const std::size_t count = u16(ifd);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t e = ifd + 2 + 12 * i;
    if (e + 12 > b.size()) break;
    const std::uint32_t tag = u16(e);
    if (std::find(tags.begin(), tags.end(), tag) == tags.end()) continue;
    TiffEntry entry{u16(e + 2), u32(e + 4), 0, e + 8};
    entry.value = entry.type == 3 ? u16(e + 8) : u32(e + 8);
    found.emplace(tag, entry);
  }
  return found;
}

// TIFF files: the Orientation and the profile (an UNDEFINED array at an offset).
PictureMetadata tiff_metadata(Bytes b) {
  PictureMetadata m;
  const auto entries = first_directory(b, {kOrientationTag, kIccTag});
  m.orientation = tiff_orientation(b, &m.tiff_orientation_offset);
  if (const auto icc = entries.find(kIccTag); icc != entries.end() && icc->second.count > 4) {
    const std::size_t offset = icc->second.value, length = icc->second.count;
    if (offset <= b.size() && length <= b.size() - offset) {
      m.icc.assign(reinterpret_cast<const char*>(b.data() + offset), length);
    }
  }
  return m;
}

// An APP1 "Exif\0\0" or eXIf / EXIF chunk payload: a TIFF structure, perhaps behind that prefix.
int exif_block_orientation(Bytes block) {
  if (has_prefix(block, 0, "Exif\0\0", 6)) block = block.subspan(6);
  return tiff_orientation(block);
}

// JPEG: APP1 Exif and APP2 ICC_PROFILE segments before the first scan (ICC.1, annex B.4: the
// profile in numbered chunks, concatenated in order).
PictureMetadata jpeg_metadata(Bytes b) {
  PictureMetadata m;
  std::map<int, std::string> icc_chunks;
  bool exif_seen = false;
  std::size_t pos = 2;
  while (pos + 4 <= b.size() && b[pos] == 0xFF) {
    const std::uint8_t marker = b[pos + 1];
    if (marker == 0xFF || marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {
      pos += marker == 0xFF ? 1 : 2;
      continue;
    }
    if (marker == 0xDA || marker == 0xD9) break;
    const std::size_t length = be16(&b[pos + 2]);
    if (length < 2 || length > b.size() - pos - 2) break;
    const Bytes payload = b.subspan(pos + 4, length - 2);
    if (marker == 0xE1 && !exif_seen && has_prefix(payload, 0, "Exif\0\0", 6)) {
      exif_seen = true;  // the first Exif segment counts (a second one is usually XMP's or junk)
      m.orientation = exif_block_orientation(payload);
    } else if (marker == 0xE2 && has_prefix(payload, 0, "ICC_PROFILE\0", 12) &&
               payload.size() >= 14) {
      icc_chunks.emplace(
          payload[12],
          std::string(reinterpret_cast<const char*>(payload.data() + 14), payload.size() - 14));
    }
    pos += 2 + length;
  }
  for (const auto& [sequence, chunk] : icc_chunks) m.icc += chunk;
  return m;
}

// PNG: the eXIf chunk (PNG 1.5 extensions, 3.7). The profile is iCCP, read through libpng.
PictureMetadata png_metadata(Bytes b) {
  PictureMetadata m;
  std::size_t pos = 8;
  while (pos + 12 <= b.size()) {
    const std::size_t length = be32(&b[pos]);
    if (length > b.size() - pos - 12) break;
    if (has_prefix(b, pos + 4, "eXIf", 4)) {
      m.orientation = exif_block_orientation(b.subspan(pos + 8, length));
      break;
    }
    if (has_prefix(b, pos + 4, "IEND", 4)) break;
    pos += 12 + length;
  }
  return m;
}

// WebP: the EXIF and ICCP chunks of an extended file (RIFF container, chunks padded to even).
PictureMetadata webp_metadata(Bytes b) {
  PictureMetadata m;
  std::size_t pos = 12;
  while (pos + 8 <= b.size()) {
    const std::size_t length = le32(&b[pos + 4]);
    if (length > b.size() - pos - 8) break;
    const Bytes payload = b.subspan(pos + 8, length);
    if (has_prefix(b, pos, "EXIF", 4)) m.orientation = exif_block_orientation(payload);
    if (has_prefix(b, pos, "ICCP", 4))
      m.icc.assign(reinterpret_cast<const char*>(payload.data()), length);
    pos += 8 + length + (length & 1);
  }
  return m;
}

}  // namespace

int tiff_orientation(Bytes tiff, std::size_t* value_offset) {
  const auto entries = first_directory(tiff, {kOrientationTag});
  const auto it = entries.find(kOrientationTag);
  if (it == entries.end() || it->second.type != 3 || it->second.count != 1) return 0;
  if (value_offset) *value_offset = it->second.value_offset;
  return static_cast<int>(it->second.value);
}

PictureMetadata read_metadata(Bytes bytes, const std::string& format, const std::string& what) {
  PictureMetadata m;
  if (format == "jpeg") m = jpeg_metadata(bytes);
  if (format == "png") m = png_metadata(bytes);
  if (format == "tiff") m = tiff_metadata(bytes);
  if (format == "webp") m = webp_metadata(bytes);
  if (m.orientation == 0) m.orientation = 1;  // no Orientation tag (or none readable): upright
  if (m.orientation < 1 || m.orientation > 8) {
    throw Error(ErrorCode::input, what + "its EXIF orientation " + std::to_string(m.orientation) +
                                      " is not one of 1-8");
  }
  return m;
}

cv::Mat apply_orientation(const cv::Mat& stored, int orientation) {
  cv::Mat out;
  switch (orientation) {
    case 2:
      cv::flip(stored, out, 1);
      break;
    case 3:
      cv::flip(stored, out, -1);
      break;
    case 4:
      cv::flip(stored, out, 0);
      break;
    case 5:
      cv::transpose(stored, out);
      break;
    case 6:
      cv::transpose(stored, out), cv::flip(out, out, 1);
      break;
    case 7:
      cv::transpose(stored, out), cv::flip(out, out, -1);
      break;
    case 8:
      cv::transpose(stored, out), cv::flip(out, out, 0);
      break;
    default:
      out = stored.clone();
      break;
  }
  return out;
}

}  // namespace charanim::detail
