#pragma once
// The device's own error and warning codes (ERRORxx, WARNINGxx), as listed in NDI's Polaris API
// Guide §6.1 (see shared/ref/ndi-combined-api.md §1.4). The simulator answers with these; the
// driver turns them into messages a technician can act on.

#include <cstdint>
#include <string>
#include <string_view>

namespace ostnav::ndi {

// The codes that have a meaning (reserved codes have no name; DeviceErrorDescription still
// answers for them).
enum class DeviceError : std::uint8_t {
  kInvalidCommand = 0x01,
  kCommandTooLong = 0x02,
  kCommandTooShort = 0x03,
  kBadCommandCrc = 0x04,
  kCommandTimedOut = 0x05,
  kBadCommParameters = 0x06,
  kWrongParameterCount = 0x07,
  kInvalidPortHandle = 0x08,
  kInvalidModeOrPriority = 0x09,
  kInvalidLed = 0x0A,
  kInvalidLedState = 0x0B,
  kInvalidInCurrentMode = 0x0C,
  kNoToolAssigned = 0x0D,
  kPortHandleNotInitialized = 0x0E,
  kPortHandleNotEnabled = 0x0F,
  kSystemNotInitialized = 0x10,
  kUnableToStopTracking = 0x11,
  kUnableToStartTracking = 0x12,
  kSromReadFault = 0x13,
  kInvalidCharacterization = 0x14,
  kUnableToInitialize = 0x15,
  kUnableToStartDiagnostic = 0x16,
  kUnableToStopDiagnostic = 0x17,
  kUnableToReadFirmwareVersion = 0x19,
  kInternalSystemError = 0x1A,
  kUnableToSetActivationSignature = 0x1C,
  kUnableToFindSromIds = 0x1D,
  kUnableToReadSrom = 0x1E,
  kUnableToWriteSrom = 0x1F,
  kUnableToSelectSrom = 0x20,
  kUnableToTestToolCurrent = 0x21,
  kToolsNotSupportedByVolume = 0x22,
  kParameterOutOfRange = 0x23,
  kUnableToSelectVolume = 0x24,
  kUnableToDetermineFeatures = 0x25,
  kTooManyTools = 0x28,
  kHeapFull = 0x2A,
  kPortHandleNotAllocated = 0x2B,
  kPortHandleUnoccupied = 0x2C,
  kAllHandlesAllocated = 0x2D,
  kIncompatibleFirmware = 0x2E,
  kInvalidPortDescription = 0x2F,
  kPortAlreadyHasHandle = 0x30,
  kInvalidInputOutputState = 0x31,
  kInvalidOperationForDevice = 0x32,
  kFeatureNotAvailable = 0x33,
  kUserParameterDoesNotExist = 0x34,
  kInvalidValueType = 0x35,
  kValueOutOfRange = 0x36,
  kArrayIndexOutOfRange = 0x37,
  kWrongParameterSize = 0x38,
  kPermissionDenied = 0x39,
  kFileNotFound = 0x3B,
  kFileWriteError = 0x3C,
  kToolDefinitionError = 0x40,
  kToolCharacteristicsNotSupported = 0x41,
  kDeviceNotPresent = 0x42,
  kSyncPortGpioFailed = 0xA2,
};

// The guide's meaning of ERRORxx for any code 0x00-0xFF: "command not valid in the current mode"
// for 0x0C, "reserved" for reserved codes, "unknown error code" for 0x00.
std::string_view DeviceErrorDescription(int code);

// "ERROR0C: command not valid in the current mode".
std::string DescribeDeviceError(int code);

// The reply word for an error, without CRC: "ERROR0C".
std::string DeviceErrorWord(DeviceError error);

// Meaning of WARNINGxx (code 0 for the bare WARNING of PINIT): 0 non-fatal tool error,
// 2-4 PENA tool-geometry conflicts, 5 default marker wavelength chosen.
std::string_view DeviceWarningDescription(int code);

}  // namespace ostnav::ndi
