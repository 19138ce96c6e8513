// The board the firmware is built for: servo ports, vectors, the MCU id
// reported in Hello. The servo pin list itself is protocol/bridge_pins.h
// (shared with the simavr harness).
#ifndef SWINGSPIN_FW_BOARD_H
#define SWINGSPIN_FW_BOARD_H

#include <avr/io.h>
#include <stdint.h>

#include "bridge_pins.h"
#include "bridge_protocol.h"

#ifndef F_CPU
#error "F_CPU must be defined (16000000UL)"
#endif

namespace fw {

#if defined(__AVR_ATmega328P__)
constexpr uint8_t kMcu = swingspin::bridge::mcu::kAtmega328p;
constexpr uint8_t kChannels = swingspin::bridge::kChannels328p;
constexpr const swingspin::bridge::PinRef* kPins = swingspin::bridge::kPins328p;
// The servo channels live on two ports: index 0 and index 1.
#define FW_SERVO_PORT0 PORTD
#define FW_SERVO_DDR0 DDRD
#define FW_SERVO_LETTER0 'D'
#define FW_SERVO_PORT1 PORTB
#define FW_SERVO_DDR1 DDRB
#define FW_SERVO_LETTER1 'B'
#define FW_USART_RX_vect USART_RX_vect
#define FW_USART_UDRE_vect USART_UDRE_vect
#elif defined(__AVR_ATmega2560__)
constexpr uint8_t kMcu = swingspin::bridge::mcu::kAtmega2560;
constexpr uint8_t kChannels = swingspin::bridge::kChannels2560;
constexpr const swingspin::bridge::PinRef* kPins = swingspin::bridge::kPins2560;
#define FW_SERVO_PORT0 PORTA
#define FW_SERVO_DDR0 DDRA
#define FW_SERVO_LETTER0 'A'
#define FW_SERVO_PORT1 PORTC
#define FW_SERVO_DDR1 DDRC
#define FW_SERVO_LETTER1 'C'
#define FW_USART_RX_vect USART0_RX_vect
#define FW_USART_UDRE_vect USART0_UDRE_vect
#else
#error "unsupported MCU: build for atmega328p or atmega2560"
#endif

constexpr uint8_t kServoPorts = 2;
static_assert(kChannels <= swingspin::bridge::kMaxChannels, "too many channels");

/// Firmware version reported in Hello.
constexpr uint8_t kFwMajor = 1;
constexpr uint8_t kFwMinor = 1;  // 1.1: Ack result stopped_bad_length

}  // namespace fw

#endif  // SWINGSPIN_FW_BOARD_H
