#include <iostream>

#include "cli.hpp"

int main(int argc, char** argv) { return palp::app::run(argc, argv, std::cout, std::cerr); }
