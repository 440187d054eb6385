/* SPDX-License-Identifier: MIT */
/* ARM semihosting (bkpt 0xAB on M-profile): text to the host's stdout and the exit status, with
 * QEMU's -semihosting-config enable=on,target=native. */
#ifndef NASRL_SEMIHOSTING_H
#define NASRL_SEMIHOSTING_H

void nasrl_write(const char* text);
/* Stops the emulator: exit status 0 when ok, else 1. */
void nasrl_exit(int ok) __attribute__((noreturn));

#endif /* NASRL_SEMIHOSTING_H */
