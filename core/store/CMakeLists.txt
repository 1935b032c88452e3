# toonstyle::store: .npy files, the versioned model repository, stored
# characters (images + rest pose; validated by the renderer) and the
# dataset store (SQLite now; DatasetStore is the seam for PostgreSQL later).
find_package(OpenSSL REQUIRED)  # SHA-256 of every stored .npy file

toonstyle_add_library(store
  SOURCES
    names.cc
    file_util.cc
    blob.cc
    npy.cc
    model_repository.cc
    character_store.cc
    dataset_store.cc
    sqlite_util.cc
    sqlite_dataset_store.cc
    job_store.cc
    sqlite_job_store.cc
  PUBLIC_DEPS
    Eigen3::Eigen
    absl::status
    absl::statusor
    absl::strings
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    absl::str_format
    SQLite::SQLite3
    OpenSSL::Crypto
    Threads::Threads)
