/// @file errors.h
/// @brief The library's error contract: typed, std-derived exceptions.
///
/// The library throws; only the CLI's `main` maps these to exit codes
/// (BadInput -> 2, ResourceLimit -> 3, IoError -> 1, DefectiveOutput -> 1, Cancelled -> 130).
#pragma once

#include <stdexcept>
#include <string>

namespace nuoffset {

/// The caller's input (a file, a parameter, a placement) is unusable.
class BadInput : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Reading or writing a file failed for reasons outside the input's content.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output would be invalid for its readers (a mesh a slicer rejects) and was not written.
class DefectiveOutput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The job was refused before allocation because it would not fit (memory, size).
class ResourceLimit : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A progress callback asked to stop, or a signal arrived.
class Cancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace nuoffset
