"""The wire protocol: generated schema tables, COBS framing with CRC-16, message codec, telemetry."""
from . import generated
from .codec import DecodeError, Message, decode_payload, encode_payload
from .framing import Frame, FrameDecoder, crc16, encode_frame
from .generated import (CHANNEL_ALL, MESSAGES, MESSAGES_BY_ID, PROTOCOL_VERSION, SCHEMA_HASH, SETTINGS,
                        SETTINGS_BY_ID, ChannelFault, Fault, Flag, Mode, ResetCause, Status)
from .telemetry import Telemetry, TelemetryDecoder

__all__ = [
    "CHANNEL_ALL", "MESSAGES", "MESSAGES_BY_ID", "PROTOCOL_VERSION", "SCHEMA_HASH", "SETTINGS", "SETTINGS_BY_ID",
    "ChannelFault", "DecodeError", "Fault", "Flag", "Frame", "FrameDecoder", "Message", "Mode", "ResetCause",
    "Status", "Telemetry", "TelemetryDecoder", "crc16", "decode_payload", "encode_frame", "encode_payload",
    "generated",
]
