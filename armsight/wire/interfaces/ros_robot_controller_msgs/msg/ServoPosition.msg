uint16 id
uint16 position     # pulses
