// Command dispatch: one handler per host->device message of the schema, checked before it acts.
#pragma once
#include <stdint.h>

#include "frame_parser.h"

namespace commands {

// Returned by a handler whose ACK is sent later (SAVE_SETTINGS, when the EEPROM write finished).
constexpr uint8_t DEFERRED = 0xFF;

// Acts on one verified frame and answers it (data reply, then ACK); counts unknown, bad-length and refused frames.
// An immediate retransmission of the last command (same seq, id and payload within 2 s) is not run again: it gets
// the ACK the original got (or, while that ACK is deferred, the deferred ACK when it is sent).
void dispatch(const link::Frame& f);
// Forgets the last command (boot).
void reset();
// The deferred command (SAVE_SETTINGS) finished with status st: sends its ACK (and remembers it for retries).
void deferred_done(uint8_t st);
// Sends the ACK of a command.
void send_ack(uint8_t seq, uint8_t id, uint8_t status);
// Sends the unsolicited IDENTIFY (boot announcement) or the reply to IDENTIFY_REQUEST.
void send_identify();

}  // namespace commands
