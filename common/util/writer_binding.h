#pragma once

// Which writer a service listens to on one topic: the first one it hears, until that writer is
// gone. Samples of any other writer are refused and counted (a second plant, a spoofer). Pure:
// writers are opaque 64-bit DDS instance handles; the node tells when the bound one has left.
//
// Without DDS Security (docs/safety.md) a spoofer that is on the domain before the real writer
// is bound instead; the plant's supervisor then never sees its answers match its states and
// refuses to engage, so the failure is safe, not silent.

#include <cstdint>

namespace stewart {

class WriterBinding {
 public:
  // True when `writer` is the bound writer, binding it when none is.
  bool Admit(std::uint64_t writer) {
    if (bound_ == 0) bound_ = writer;
    if (writer == bound_) return true;
    ++refused_;
    return false;
  }
  enum class Verdict { kAdmitted, kRebound, kRefused };
  // Admit, except that a sample of another writer when the bound one is no longer matched
  // (is_matched(bound) false: it left the domain) rebinds to that writer.
  template <typename IsMatched>
  Verdict AdmitOrRebind(std::uint64_t writer, IsMatched is_matched) {
    if (Admit(writer)) return Verdict::kAdmitted;
    if (is_matched(bound_)) return Verdict::kRefused;
    --refused_;  // not a refusal after all
    Release();
    Admit(writer);
    return Verdict::kRebound;
  }
  // The bound writer has left the domain: the next writer heard is bound.
  void Release() {
    bound_ = 0;
    ++rebinds_;
  }
  std::uint64_t bound() const { return bound_; }
  std::uint64_t refused() const { return refused_; }
  std::uint64_t rebinds() const { return rebinds_; }

 private:
  std::uint64_t bound_ = 0;
  std::uint64_t refused_ = 0;
  std::uint64_t rebinds_ = 0;
};

}  // namespace stewart
