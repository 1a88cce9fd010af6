// Native test runner for the firmware core.
//   core_tests list                 names of every case
//   core_tests run NAME...          runs cases (each on a freshly booted core); prints "PASS name" / "FAIL name"
//   core_tests crc HEX...           CRC-16 of each byte string (for comparison with binascii.crc_hqx)
//   core_tests cobs HEX...          COBS encoding of each byte string (a hex argument "-" is the empty string)
//   core_tests fuzz N SEED          parser + app fuzz with N frames; prints one JSON line of counts
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <string>

#include "check.h"
#include "cobs.h"
#include "crc16.h"
#include "fuzz.h"
#include "test_platform.h"

int check_failures;
std::string check_note;

// The list every TEST() adds itself to.
std::vector<TestCase>& registry() {
  static std::vector<TestCase> r;
  return r;
}

// Appends "key=value" to the case's note.
void note(const char* key, double value) {
  char buf[96];
  snprintf(buf, sizeof(buf), " %s=%.6g", key, value);
  check_note += buf;
}

// Bytes of a hex string.
static std::vector<uint8_t> unhex(const char* s) {
  std::vector<uint8_t> out;
  if (!strcmp(s, "-")) return out;
  for (size_t i = 0; s[i] && s[i + 1]; i += 2) {
    char b[3] = {s[i], s[i + 1], 0};
    out.push_back((uint8_t)strtoul(b, nullptr, 16));
  }
  return out;
}

// Runs the named cases (or lists them, or the codec and fuzz helpers).
int main(int argc, char** argv) {
  if (argc >= 2 && !strcmp(argv[1], "list")) {
    for (const TestCase& t : registry()) printf("%s\n", t.name);
    return 0;
  }
  if (argc >= 3 && !strcmp(argv[1], "crc")) {
    for (int a = 2; a < argc; ++a) {
      std::vector<uint8_t> d = unhex(argv[a]);
      printf("%04x\n", crc16::compute(d.data(), (uint16_t)d.size()));
    }
    return 0;
  }
  if (argc >= 3 && !strcmp(argv[1], "cobs")) {
    for (int a = 2; a < argc; ++a) {
      std::vector<uint8_t> d = unhex(argv[a]);
      std::vector<uint8_t> out(d.size() + 2);
      uint8_t n = cobs::encode(d.data(), (uint8_t)d.size(), out.data());
      for (uint8_t i = 0; i < n; ++i) printf("%02x", out[i]);
      printf("\n");
    }
    return 0;
  }
  if (argc == 4 && !strcmp(argv[1], "fuzz")) return fuzz::run(strtoul(argv[2], nullptr, 10), strtoul(argv[3], nullptr, 10));
  if (argc >= 3 && !strcmp(argv[1], "run")) {
    int failed = 0;
    for (int a = 2; a < argc; ++a) {
      bool found = false;
      for (const TestCase& t : registry()) {
        if (strcmp(t.name, argv[a])) continue;
        found = true;
        check_failures = 0;
        check_note.clear();
        sim::reset(true);
        sim::boot();
        t.fn();
        printf("%s %s%s\n", check_failures ? "FAIL" : "PASS", t.name, check_note.c_str());
        if (check_failures) ++failed;
      }
      if (!found) {
        printf("FAIL %s (no such case)\n", argv[a]);
        ++failed;
      }
    }
    return failed ? 1 : 0;
  }
  fprintf(stderr, "usage: core_tests list | run NAME... | crc HEX | cobs HEX | fuzz N SEED\n");
  return 2;
}
