#pragma once
// Atomic output. Every file charanim writes goes to a temporary file in the target's folder and
// is renamed into place only when complete, so a failure (or Ctrl-C) never leaves a partial file.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace charanim {

class AtomicFile {
 public:
  // Creates an empty temporary file beside `target`; its name ends with `target`'s extension so
  // that extension-driven encoders pick the right format. Throws Error(input) when the folder is
  // missing or not writable.
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();  // removes the temporary file unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }

  // Replaces the temporary file's content with `contents`, checking every write and the close
  // (a full disk is an Error(input), never a short file). Does not commit.
  void write(std::string_view contents) const;

  // Renames the temporary file onto the target. Throws Error(input) on failure.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// A hidden temporary folder beside `target` for an output made of many files (numbered frames):
// the files are written inside it and moved to their names at the end. The folder takes one slot
// of the signal handler's registry whatever the number of files, and goes with all it holds
// unless every file was moved out.
class StagingFolder {
 public:
  // Creates ".<stem>.charanim-<pid>-<n>.d" in `target`'s folder. Throws Error(input) when the
  // folder is missing or not writable.
  explicit StagingFolder(const std::filesystem::path& target);
  ~StagingFolder();  // removes the folder and whatever is still in it
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  const std::filesystem::path& path() const { return path_; }

  // Writes `contents` to the file `name` inside the folder, checking every write. Throws
  // Error(input) naming `shown_as` (the file's final name).
  void write(const std::string& name, std::string_view contents, const std::filesystem::path& shown_as) const;

  // Moves the folder's files onto their destinations (names[i] → destinations[i]) and removes the
  // folder; when one move fails, the ones already made are undone and Error(input) is thrown.
  void move_out(const std::vector<std::string>& names,
                const std::vector<std::filesystem::path>& destinations);

 private:
  std::filesystem::path path_;
};

// Writes `contents` to `path` atomically.
void write_file_atomic(const std::filesystem::path& path, std::string_view contents);

// Throws Error(usage) when `output` names the same file as `input` (so the input is never
// overwritten). Either may not exist yet.
void ensure_not_same_file(const std::filesystem::path& input, const std::filesystem::path& output);

// Removes every temporary file and staging folder still registered (for signal handlers:
// async-signal-safe).
void remove_pending_temporaries() noexcept;

}  // namespace charanim
