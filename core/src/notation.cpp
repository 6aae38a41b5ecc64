#include "palp/core/notation.hpp"
