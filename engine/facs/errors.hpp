#pragma once
// Errors for FACS data files. Every message names the file (or the origin given to a parse
// function), then the field as a path such as units."12".muscles."Left_Zygomatic_Major", then
// what is wrong with it.

#include <stdexcept>

namespace facsimile::facs {

class FacsDataError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// data/facs/au_catalogue.json cannot be used.
class CatalogueError : public FacsDataError {
  public:
    using FacsDataError::FacsDataError;
};

/// An AU library file cannot be read or written, or a recorded entry is invalid.
class LibraryError : public FacsDataError {
  public:
    using FacsDataError::FacsDataError;
};

/// A co-occurrence rules file cannot be used.
class RulesError : public FacsDataError {
  public:
    using FacsDataError::FacsDataError;
};

/// An expressions file cannot be used.
class ExpressionSetError : public FacsDataError {
  public:
    using FacsDataError::FacsDataError;
};

}  // namespace facsimile::facs
