// The driver of every fuzz target when the compiler has no libFuzzer (GCC):
// each input file (or every file of each directory) is run through
// LLVMFuzzerTestOneInput once, then `--mutations N` seeded variants of it
// (bit flips, byte changes, truncations, duplications, splices with other
// inputs). Not a coverage-guided fuzzer — that is the `fuzz` preset's
// libFuzzer build (docs/testing.md) — but it runs every target over more than
// its seeds in every ctest run.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

void run(const std::string& bytes) {
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

std::string mutate(std::string s, const std::vector<std::string>& inputs, std::mt19937_64& rng) {
  auto pick = [&](std::size_t n) { return n == 0 ? std::size_t{0} : static_cast<std::size_t>(rng() % n); };
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    switch (rng() % 7) {
      case 0:  // flip a bit
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << (rng() % 8));
        break;
      case 1:  // an interesting byte
        if (!s.empty()) {
          static const char kBytes[] = {'\0', '"', '\\', '{', '}', '[', ']', ',', ':', '\n', '-', '9', 'e', '\xff'};
          s[pick(s.size())] = kBytes[pick(sizeof kBytes)];
        }
        break;
      case 2:  // truncate
        s.resize(pick(s.size() + 1));
        break;
      case 3: {  // duplicate a slice
        if (s.empty()) break;
        const std::size_t b = pick(s.size()), n = 1 + pick(std::min<std::size_t>(s.size() - b, 64));
        s.insert(pick(s.size() + 1), s.substr(b, n));
        break;
      }
      case 4: {  // erase a slice
        if (s.empty()) break;
        const std::size_t b = pick(s.size());
        s.erase(b, 1 + pick(std::min<std::size_t>(s.size() - b, 32)));
        break;
      }
      case 5: {  // splice in part of another input
        const std::string& o = inputs[pick(inputs.size())];
        if (o.empty()) break;
        const std::size_t b = pick(o.size());
        s.insert(pick(s.size() + 1), o.substr(b, 1 + pick(std::min<std::size_t>(o.size() - b, 128))));
        break;
      }
      default: {  // a big number
        static const char* kNumbers[] = {"1e308", "-1e308", "18446744073709551616", "-0", "1e-320", "99999999999"};
        s.insert(pick(s.size() + 1), kNumbers[pick(6)]);
        break;
      }
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  long mutations = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--mutations" && i + 1 < argc) {
      mutations = std::strtol(argv[++i], nullptr, 10);
      continue;
    }
    const std::filesystem::path p(arg);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else {
      files.push_back(p);
    }
  }
  if (files.empty()) {
    std::cerr << "usage: " << argv[0] << " [--mutations N] <corpus dir or files>...\n";
    return 2;
  }
  std::sort(files.begin(), files.end());
  std::vector<std::string> inputs;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    inputs.emplace_back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  std::mt19937_64 rng(0x5eed);
  long runs = 0;
  for (const auto& bytes : inputs) {
    run(bytes);
    ++runs;
    for (long m = 0; m < mutations; ++m, ++runs) run(mutate(bytes, inputs, rng));
  }
  std::cout << "ran " << runs << " inputs (" << inputs.size() << " seeds, " << mutations << " mutations each)\n";
  return 0;
}
