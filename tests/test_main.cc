// The one Boost.Test main of each test executable; suites live in *_test.cc.
#define BOOST_TEST_MODULE rampart
#include <boost/test/unit_test.hpp>
