int32 id            # motor id
int32 goal          # commanded position (pulses)
int32 position      # current position (pulses)
int32 error         # goal - position
int32 voltage       # mV
