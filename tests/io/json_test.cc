// The io layer's JSON reader: every error names the file, the field path and what
// was expected; limits (depth, duplicates, overflow) are refused, not crashed on.
#include "rampart/io/json.h"

#include "io_test_util.h"

namespace io = rampart::io;
using rampart::testing::Has;
using rampart::testing::InputErrorOf;

BOOST_AUTO_TEST_SUITE(json_test)

BOOST_AUTO_TEST_CASE(parse_errors_name_file_and_field) {
  std::string m = InputErrorOf([] { io::ParseJson(R"({"a": {"b": [1, 2, 1e999]}})", "f.json"); });
  BOOST_TEST(Has(m, "f.json: field 'a.b[3]': expected a number within the range of a double"), m);
  m = InputErrorOf([] { io::ParseJson(R"({"a": 1, "b": {"c": 2, "c": 3}})", "f.json"); });
  BOOST_TEST(Has(m, "f.json: field 'b.c': expected each key once in an object, got 'c' twice"), m);
  m = InputErrorOf([] { io::ParseJson("{\"a\":\n NaN}", "f.json"); });
  BOOST_TEST(Has(m, "f.json: field 'a': expected a finite number (JSON has no NaN or Infinity), got NaN at line 2"), m);
  m = InputErrorOf([] { io::ParseJson("{\"a\": [1, }", "f.json"); });
  BOOST_TEST(Has(m, "f.json: field 'a': expected valid JSON, got a syntax error at line 1"), m);
}

BOOST_AUTO_TEST_CASE(depth_limit_stops_early) {
  // 50 MB of '[' would take minutes and gigabytes to build; the limit stops at 65.
  const std::string deep(50'000'000, '[');
  const std::string m = InputErrorOf([&] { io::ParseJson(deep, "deep.json"); });
  BOOST_TEST(Has(m, "deep.json: field '[1][1]"), m.substr(0, 80));
  BOOST_TEST(Has(m, "expected JSON nested at most 64 levels deep (the depth limit)"), m.substr(m.size() - 120));
  BOOST_TEST(io::ParseJson("[[[1]]]", "ok.json", 3)[0][0][0] == 1);
  BOOST_TEST(!InputErrorOf([] { io::ParseJson("[[[[1]]]]", "x.json", 3); }).empty());
}

BOOST_AUTO_TEST_CASE(object_reader_types_and_unknown_keys) {
  const io::Json j = io::ParseJson(
      R"({"n": 3, "x": 2.5, "flag": 1, "name": 7, "list": ["a", 2], "big": 1e300, "child": {"k": true}})", "g.json");
  // The reader copies the file name (json.h), so a temporary name is safe: it kept a
  // reference once, which the sanitizer stage reported here (stack-use-after-scope).
  const std::string h_json = "h.json";
  const io::JsonObject o(j, "", std::string("g.json"), {"n", "x", "flag", "name", "list", "big", "child"});
  BOOST_TEST(o.Integer("n", 1, 10) == 3);
  BOOST_TEST(o.Number("x") == 2.5);
  BOOST_TEST(Has(InputErrorOf([&] { o.Integer("x"); }), "g.json: field 'x': expected an integer, got 2.5"));
  BOOST_TEST(Has(InputErrorOf([&] { o.Integer("n", 5, 9); }), "field 'n': expected an integer in 5..9, got 3"));
  BOOST_TEST(Has(InputErrorOf([&] { o.Bool("flag"); }), "g.json: field 'flag': expected true or false, got 1"));
  BOOST_TEST(Has(InputErrorOf([&] { o.String("name"); }), "field 'name': expected a string, got 7"));
  BOOST_TEST(Has(InputErrorOf([&] { o.Strings("list"); }), "field 'list[2]': expected a string, got 2"));
  BOOST_TEST(Has(InputErrorOf([&] { o.NumberIn("big", 0, 1000, "veh/s"); }),
                 "field 'big': expected a number in [0, 1000] veh/s, got 1e+300"));
  BOOST_TEST(Has(InputErrorOf([&] { o.Number("missing"); }), "field 'missing': expected a required number, got nothing (missing)"));
  BOOST_TEST(o.Child("child", {"k"}).Bool("k"));
  BOOST_TEST(Has(InputErrorOf([&] { o.Child("child", {"upper"}); }),
                 "g.json: field 'child.k': expected one of the known fields (upper), got an unknown field"));
  BOOST_TEST(Has(InputErrorOf([&] { io::JsonObject(j["x"], "x", "g.json", {}); }), "field 'x': expected an object"));
  // Integers beyond 64 bits.
  const io::Json huge = io::ParseJson(R"({"i": 99999999999999999999, "u": 18446744073709551615})", "h.json");
  const io::JsonObject h(huge, "", h_json, {"i", "u"});
  BOOST_TEST(Has(InputErrorOf([&] { h.Integer("i"); }), "field 'i': expected an integer"));
  BOOST_TEST(Has(InputErrorOf([&] { h.Integer("u"); }), "field 'u': expected an integer"));
}

BOOST_AUTO_TEST_SUITE_END()
