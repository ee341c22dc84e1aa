// civnav-eval: one checked decode of a log event, shared by the displacement, corner, stripe and
// beacon scoring: the whole event decodes and the message passes the runtime's validation.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include "civnav/runtime/validate.h"

namespace civnav::evalapp {

template <class T>
bool Decode(const lcm::LogEvent* ev, T* msg) {
  return msg->decode(ev->data, 0, ev->datalen) == ev->datalen &&
         civnav::runtime::Validate(*msg).empty();
}

}  // namespace civnav::evalapp
