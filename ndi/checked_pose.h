#pragma once
// Internal to ndi/: turns the seven numbers of a decoded record into a transform without
// throwing. A quaternion whose norm is not 1 within kQuaternionNormTolerance, or a number that
// is not finite, is a malformed reply, not a pose.

#include "core/rigid_transform.h"
#include "ndi/decode_error.h"

#include <string_view>

namespace ostnav::ndi::detail {

// `reply` and `handle` name the record in the error message (built only on failure).
Result<Rigid3> CheckedPose(const NdiPose& q0_qx_qy_qz_tx_ty_tz, std::string_view reply, int handle);

}  // namespace ostnav::ndi::detail
