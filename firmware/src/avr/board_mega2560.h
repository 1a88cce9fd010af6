// Pin map of the softgrip controller on an Arduino Mega 2560 -- the only place pins are named.
// Documented for people in hardware/pins.md; keep both in step.
#pragma once

// Analog inputs (ADC channel numbers; A0 = 0 ... A15 = 15).
#define SG_ADC_PRESSURE(ch) (ch)        // channel pressure sensors on A0..A7 (A0..A3 by default)
#define SG_ADC_SUPPLY 4                 // optional supply-pressure sensor on A4 (only with <= 4 channels)
#define SG_ADC_POT(ch) (8 + (ch))       // manual-duty potentiometers on A8..A11

// Supply valves: channel i on PORTA bit i (Arduino D22 + i).
#define SG_VALVE_DDR DDRA
#define SG_VALVE_PORT PORTA
// Optional exhaust valves (2/2 pairs): channel i on PORTC bit i (Arduino D37 - i).
#define SG_EXHAUST_DDR DDRC
#define SG_EXHAUST_PORT PORTC

// Pump MOSFET gate: D10 = PB4 = OC2A, Timer2 fast PWM (WGM 3), ~7.8 kHz.
#define SG_PUMP_DDR DDRB
#define SG_PUMP_BIT 4

// Status LED: D13 = PB7.
#define SG_LED_DDR DDRB
#define SG_LED_PORT PORTB
#define SG_LED_BIT 7

// E-stop: D2 = PE4, active low, internal pull-up; polled in the control tick (no interrupt).
#define SG_ESTOP_DDR DDRE
#define SG_ESTOP_PORT PORTE
#define SG_ESTOP_PIN PINE
#define SG_ESTOP_BIT 4

// Cycle instrument: GPIOR0 = 1 during the control tick, 0 otherwise (the emulator watches writes to it).
#define SG_TICK_MARK GPIOR0
// Bit 0 of GPIOR1: a control tick is due or running (the ADC round start skips the period; an I/O register:
// one `in` for the compare B handler).
#define SG_TICK_BUSY GPIOR1
#define SG_TICK_BUSY_BIT 0
// GPIOR2: the UART transmit ring's tail (the UDRE handler's index, one cycle to read or write).
#define SG_UART_TX_TAIL GPIOR2

// UART0 (USB via the 16U2): 250000 Bd by default, U2X, exact at 16 MHz.
#ifndef SG_BAUD
#define SG_BAUD 250000UL
#endif
