// Records written to disk as the run goes: a directory of one NumPy .npy file per recorded channel
// (record.hpp), readable with numpy alone:
//
//   np.load(dir / "platform_velocity.npy", mmap_mode="r")   # (rows, n) float64 or float32
//
// Each file is NPY format 1.0: a 128-byte header (magic, version, the dict of descr, fortran_order
// = False and shape, padded with spaces) followed by the rows in C order. t is float64, engaged
// bool, status uint8, every other channel float64 or float32 (record_dtype); t, engaged and
// status are 1-D (rows,), the others (rows, columns). The header is written at begin() with the
// rows to come; rows are buffered per channel and appended in chunks, and end() rewrites the header
// with the rows actually written when the run stopped early, so an interrupted run (Ctrl-C, a full
// disk) still leaves a valid directory of its first rows.
//
// The sink runs in the simulator's loop (no Python, no GIL): plain C++ and stdio.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Core>

#include "../status.hpp"
#include "record.hpp"

namespace skyreach::sim {

// How one recorded channel is stored: its place in a row, its columns and numpy type.
struct StoredChannel {
  int channel = 0;
  Eigen::Index offset = 0, columns = 0;
  char type = 'd';           // 'd' float64, 'f' float32, 'b' bool, 'u' uint8
  std::size_t itemsize = 8;  // bytes per value
  bool one_dimensional = false;

  std::size_t row_bytes() const { return itemsize * static_cast<std::size_t>(columns); }
  // Writes this channel's values of `row` (the loop's doubles) into `out`, stored as `type`.
  void store(const double* row, char* out) const {
    const double* v = row + offset;
    switch (type) {
      case 'd': std::memcpy(out, v, row_bytes()); break;
      case 'f':
        for (Eigen::Index j = 0; j < columns; ++j) {
          const float x = static_cast<float>(v[j]);
          std::memcpy(out + 4 * j, &x, 4);
        }
        break;
      case 'b':
        for (Eigen::Index j = 0; j < columns; ++j) out[j] = v[j] != 0.0 ? 1 : 0;
        break;
      default:  // 'u'
        for (Eigen::Index j = 0; j < columns; ++j) out[j] = static_cast<char>(static_cast<std::uint8_t>(v[j]));
        break;
    }
  }
};

// The recorded channels of a layout, in record order, as they are stored.
inline std::vector<StoredChannel> stored_channels(const RecordLayout& L) {
  std::vector<StoredChannel> out;
  for (int c = 0; c < channel_count; ++c) {
    if (!L.recorded[c]) continue;
    StoredChannel s;
    s.channel = c;
    s.offset = L.offset[c];
    s.columns = L.columns[c];
    s.one_dimensional = record_channels[c].width == Width::One;
    switch (record_channels[c].kind) {
      case ChannelKind::Time: s.type = 'd', s.itemsize = 8; break;
      case ChannelKind::Bool: s.type = 'b', s.itemsize = 1; break;
      case ChannelKind::Code: s.type = 'u', s.itemsize = 1; break;
      case ChannelKind::Real:
        s.type = L.dtype == RecordDtype::Float32 ? 'f' : 'd';
        s.itemsize = L.dtype == RecordDtype::Float32 ? 4 : 8;
        break;
    }
    out.push_back(s);
  }
  return out;
}

namespace detail {

inline bool little_endian() {
  const std::uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// numpy's type string of a stored type ('<f8', '|b1', ...).
inline std::string npy_descr(char type) {
  const char order = little_endian() ? '<' : '>';
  switch (type) {
    case 'd': return std::string(1, order) + "f8";
    case 'f': return std::string(1, order) + "f4";
    case 'b': return "|b1";
    default: return "|u1";
  }
}

}  // namespace detail

// The fixed size of every header the sink writes: room for any shape, a multiple of 64 (numpy's
// alignment), so the header can be rewritten in place.
inline constexpr std::size_t npy_header_bytes = 128;

// The NPY 1.0 header of an array of `rows` (x `columns` unless one-dimensional) values of `type`.
inline std::string npy_header(char type, long long rows, long long columns, bool one_dimensional) {
  std::string dict = "{'descr': '" + detail::npy_descr(type) + "', 'fortran_order': False, 'shape': (" +
                     std::to_string(rows) + (one_dimensional ? "," : ", " + std::to_string(columns)) + "), }";
  const std::size_t prefix = 10;  // magic (6), version (2), header length (2)
  dict.resize(npy_header_bytes - prefix - 1, ' ');
  dict += '\n';
  const std::uint16_t len = static_cast<std::uint16_t>(dict.size());
  std::string h("\x93NUMPY\x01\x00", 8);
  h += static_cast<char>(len & 0xff);
  h += static_cast<char>(len >> 8);
  return h + dict;
}

// Free bytes for an unprivileged user on the file system holding `path` (or its nearest existing
// parent); -1 if it cannot be told.
inline double free_disk_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path p = path;
  while (!p.empty() && !std::filesystem::exists(p, ec)) {
    const std::filesystem::path parent = p.parent_path();
    if (parent == p) break;
    p = parent;
  }
  if (p.empty()) p = ".";
  const std::filesystem::space_info s = std::filesystem::space(p, ec);
  if (ec) return -1.0;
  return static_cast<double>(s.available);
}

// Makes `dir` ready for a run's records of `bytes`: creates it (and its parents) if missing,
// refuses one that is not a directory or not empty (a run never mixes its files with others'),
// and refuses a run whose records would not fit in the free space. Errors name "record_dir".
inline ConfigStatus prepare_record_dir(const std::string& dir, double bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p(dir);
  if (dir.empty())
    return ConfigStatus::error(ConfigCode::InvalidOption, "record_dir", "is empty; give the path of a directory");
  const double free = free_disk_bytes(p);
  if (free >= 0.0 && bytes > free)
    return ConfigStatus::error(ConfigCode::InvalidRange, "record_dir",
                               "the records need %.3g GB but %s has only %.3g GB free; give a directory on a disk "
                               "with room, or record less (simulation.record_every, simulation.record, "
                               "simulation.record_dtype = 'float32') or shorten simulation.duration",
                               bytes / 1e9, dir.c_str(), free / 1e9);
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec))
      return ConfigStatus::error(ConfigCode::InvalidOption, "record_dir",
                                 "%s exists and is not a directory; give a new or empty directory", dir.c_str());
    if (!fs::is_empty(p, ec) || ec)
      return ConfigStatus::error(ConfigCode::InvalidOption, "record_dir",
                                 "%s is not empty; give a new or empty directory (a run's records are never mixed "
                                 "with other files)",
                                 dir.c_str());
    return ConfigStatus::success();
  }
  fs::create_directories(p, ec);
  if (ec)
    return ConfigStatus::error(ConfigCode::InvalidOption, "record_dir", "cannot create %s: %s", dir.c_str(),
                               ec.message().c_str());
  return ConfigStatus::success();
}

// Writes every recorded channel to <dir>/<name>.npy as the rows come (see the top of this file).
// The directory must exist (prepare_record_dir()). On a failed write, write() returns false (the
// run stops), error() says which file and why, and the files hold the rows written before it.
class NpySink final : public RecordSink {
 public:
  // chunk_rows: rows buffered per channel between writes; 0 picks about 4 MB of buffers in all
  // (between 1024 and 65536 rows).
  explicit NpySink(std::string dir, Eigen::Index chunk_rows = 0) : dir_(std::move(dir)), chunk_(chunk_rows) {}
  ~NpySink() override {
    if (open_) end(rows_);
  }
  NpySink(const NpySink&) = delete;
  NpySink& operator=(const NpySink&) = delete;

  bool begin(const RecordLayout& layout, Eigen::Index rows) override {
    channels_ = stored_channels(layout);
    planned_ = rows;
    rows_ = buffered_ = written_ = 0;
    error_.clear();
    std::size_t row_bytes = 0;
    for (const StoredChannel& c : channels_) row_bytes += c.row_bytes();
    if (chunk_ <= 0) {
      const Eigen::Index target = static_cast<Eigen::Index>((4u << 20) / (row_bytes > 0 ? row_bytes : 1));
      chunk_ = target < 1024 ? 1024 : target > 65536 ? 65536 : target;
    }
    files_.clear();
    for (const StoredChannel& c : channels_) {
      File f;
      f.path = (std::filesystem::path(dir_) / (std::string(record_channels[c.channel].name) + ".npy")).string();
      errno = 0;
      f.fp.reset(std::fopen(f.path.c_str(), "wb"));
      if (!f.fp) {
        fail(f.path, "cannot create");
        std::error_code ec;
        for (File& made : files_) {
          made.fp.reset();
          std::filesystem::remove(made.path, ec);
        }
        files_.clear();
        return false;
      }
      f.buffer.resize(c.row_bytes() * static_cast<std::size_t>(chunk_));
      files_.push_back(std::move(f));
    }
    open_ = true;
    for (std::size_t i = 0; i < files_.size(); ++i)
      if (!write_header(i, planned_)) return false;
    return true;
  }

  bool write(Eigen::Index row, const double* values) override {
    if (!open_ || row != rows_) {
      errno = 0;
      return fail(dir_, "rows out of order in");
    }
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      const StoredChannel& c = channels_[i];
      c.store(values, files_[i].buffer.data() + static_cast<std::size_t>(buffered_) * c.row_bytes());
    }
    ++buffered_;
    ++rows_;
    return buffered_ < chunk_ || flush();
  }

  void end(Eigen::Index rows_written) override {
    if (!open_) return;
    if (error_.empty()) flush();
    // What was written, whatever the run planned: the header then matches the data.
    const Eigen::Index rows = error_.empty() ? rows_written : written_;
    if (rows != planned_)
      for (std::size_t i = 0; i < files_.size(); ++i) write_header(i, rows);
    for (std::size_t i = 0; i < files_.size(); ++i) {
      File& f = files_[i];
      errno = 0;
      if (f.fp && std::fclose(f.fp.release()) != 0 && error_.empty()) fail(f.path, "cannot close");
    }
    if (!error_.empty()) {
      // A failed append may have left part of a chunk in some files: cut each to its header's rows.
      std::error_code ec;
      for (std::size_t i = 0; i < files_.size(); ++i)
        std::filesystem::resize_file(
            files_[i].path, npy_header_bytes + channels_[i].row_bytes() * static_cast<std::size_t>(written_), ec);
    }
    open_ = false;
  }

  const std::string& directory() const { return dir_; }
  // Why a write failed ("" if none), naming the file.
  const std::string& error() const { return error_; }
  // Rows on disk: every row handed over, or (after an error) those flushed before it.
  Eigen::Index rows_on_disk() const { return error_.empty() ? rows_ : written_; }
  Eigen::Index chunk_rows() const { return chunk_; }
  // The files written, in record order.
  std::vector<std::string> paths() const {
    std::vector<std::string> p;
    for (const File& f : files_) p.push_back(f.path);
    return p;
  }

 private:
  struct Closer {
    void operator()(std::FILE* f) const {
      if (f) std::fclose(f);
    }
  };
  struct File {
    std::string path;
    std::unique_ptr<std::FILE, Closer> fp;
    std::vector<char> buffer;
  };

  bool fail(const std::string& path, const char* what) {
    if (error_.empty()) {
      const int e = errno;
      error_ = std::string(what) + " " + path + (e ? std::string(": ") + std::strerror(e) : std::string());
    }
    return false;
  }

  bool write_header(std::size_t i, Eigen::Index rows) {
    File& f = files_[i];
    const StoredChannel& c = channels_[i];
    const std::string h =
        npy_header(c.type, static_cast<long long>(rows), static_cast<long long>(c.columns), c.one_dimensional);
    errno = 0;
    if (std::fseek(f.fp.get(), 0, SEEK_SET) != 0 || std::fwrite(h.data(), 1, h.size(), f.fp.get()) != h.size() ||
        std::fflush(f.fp.get()) != 0)
      return fail(f.path, "cannot write the header of");
    if (std::fseek(f.fp.get(), 0, SEEK_END) != 0) return fail(f.path, "cannot seek in");
    return true;
  }

  // Appends the buffered rows to every file.
  bool flush() {
    if (buffered_ == 0) return true;
    for (std::size_t i = 0; i < files_.size(); ++i) {
      const std::size_t n = channels_[i].row_bytes() * static_cast<std::size_t>(buffered_);
      errno = 0;
      if (std::fwrite(files_[i].buffer.data(), 1, n, files_[i].fp.get()) != n || std::fflush(files_[i].fp.get()) != 0)
        return fail(files_[i].path, "cannot write");  // end() keeps the rows every file holds
    }
    written_ += buffered_;
    buffered_ = 0;
    return true;
  }

  std::string dir_;
  Eigen::Index chunk_ = 0;
  std::vector<StoredChannel> channels_;
  std::vector<File> files_;
  Eigen::Index planned_ = 0, rows_ = 0, buffered_ = 0, written_ = 0;
  bool open_ = false;
  std::string error_;
};

}  // namespace skyreach::sim
