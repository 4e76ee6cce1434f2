// Copies a file with one bit flipped in its middle byte: for a trajectory blob that is
// a basis centre or weight, past the header and the counts, so that only the CRC-32
// can tell the copy from a valid blob (the bit-flipped flash the parser must reject).
//
//   flip_byte IN OUT

#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: flip_byte IN OUT\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in || bytes.empty()) {
    std::fprintf(stderr, "flip_byte: %s: cannot read, or empty\n", argv[1]);
    return 1;
  }
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x01);
  std::ofstream out(argv[2], std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out.flush()) {
    std::fprintf(stderr, "flip_byte: %s: cannot write\n", argv[2]);
    return 1;
  }
  return 0;
}
