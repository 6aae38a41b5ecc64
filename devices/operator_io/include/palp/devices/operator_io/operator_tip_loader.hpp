#pragma once
// Weights hung by hand: the operator hangs each load on the pulley and confirms at a prompt
// (Enter on the terminal), or, with `confirmed` (--yes), the instructions are only printed and
// each step is taken as done. A stop request (SIGINT) ends a wait with kInterrupted; once it has
// come, remove() prints its instruction without waiting, since the operator must still take
// the weights off.

#include <atomic>
#include <ostream>

#include "palp/devices/operator_io/tip_loader.hpp"

namespace palp::devices::operator_io {

class OperatorTipLoader final : public TipLoader {
 public:
  // `input_fd`: where the confirmations are read (standard input, a terminal).
  OperatorTipLoader(std::ostream& prompt, int input_fd, bool confirmed, const std::atomic<bool>& stop);

  devices::Status apply(double mass_g, double direction_rad) override;
  devices::Status remove() override;

 private:
  devices::Status confirm(const std::string& instruction);

  std::ostream& prompt_;
  int input_fd_;
  bool confirmed_;
  const std::atomic<bool>& stop_;
  bool loaded_ = true;  // unknown at first: the operator is asked to clear the pulley
};

}  // namespace palp::devices::operator_io
