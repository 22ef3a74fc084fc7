// SPDX-License-Identifier: Apache-2.0
// The HDF5 reader under convert, replay and strainflow.read: any file is
// read as scans or refused (std::runtime_error); never a crash or a hang of
// the reader's process, a read of another file (external storage, external
// links, virtual datasets) or an allocation the file merely claims. libhdf5
// runs in the reader's child process (hdf5_scans.cpp says why), so the
// fuzzer sees the coverage of the parent's side only; the seeds are the
// product's own .h5 and crafted ones as python/tests/test_hostile.py makes
// them with h5py. Inputs that crashed or hung libhdf5 there are kept in the
// corpus: the reader must refuse them.
#include <strainflow/hdf5_scans.hpp>

#include <string>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = sf::fuzz::write_input("hdf5", data, size);
  if (path.empty() || !sf::h5::Reader::is_hdf5(path)) return 0;
  try {
    sf::h5::Reader r(path, 2000);  // a library stuck in a loop: refused after 2 s, within -timeout
    sf::rec::BlockData b;
    for (int k = 0; k < 100000 && r.next(b) == sf::rec::ReadStatus::kBlock; ++k) {
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
