#include "link_counters.h"

#include <string.h>

#include "platform.h"

namespace link {

Counters counters;

// Zeroes every counter.
void reset() { memset(&counters, 0, sizeof(counters)); }

// Sum of the receive error counters plus UART overflows (telemetry `rx_errors`, wraps).
uint16_t rx_errors() {
  return (uint16_t)(counters.rx_crc_errors + counters.rx_cobs_errors + counters.rx_length_errors +
                    counters.rx_unknown + counters.rx_overflows + platform::uart_rx_overflows());
}

}  // namespace link
