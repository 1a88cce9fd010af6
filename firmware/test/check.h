// Minimal test registry for the native core tests: TEST(name) registers a case, CHECK records failures.
#pragma once
#include <stdio.h>

#include <string>
#include <vector>

struct TestCase {
  const char* name;
  void (*fn)();
};

std::vector<TestCase>& registry();
extern int check_failures;
extern std::string check_note;  // extra numbers printed with the result

struct Register {
  Register(const char* name, void (*fn)()) { registry().push_back({name, fn}); }
};

#define TEST(name)                                   \
  static void test_##name();                         \
  static Register reg_##name(#name, test_##name);    \
  static void test_##name()

#define CHECK(cond)                                                                   \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      ++check_failures;                                                               \
      fprintf(stderr, "  CHECK failed %s:%d: %s\n", __FILE__, __LINE__, #cond);       \
    }                                                                                 \
  } while (0)

#define CHECK_MSG(cond, ...)                                                          \
  do {                                                                                \
    if (!(cond)) {                                                                    \
      ++check_failures;                                                               \
      fprintf(stderr, "  CHECK failed %s:%d: %s: ", __FILE__, __LINE__, #cond);       \
      fprintf(stderr, __VA_ARGS__);                                                   \
      fprintf(stderr, "\n");                                                          \
    }                                                                                 \
  } while (0)

// Appends "key=value" to the note printed after the case.
void note(const char* key, double value);
