# A point in time: seconds and nanoseconds since the clock's epoch (the Unix epoch for the system clock).
int32 sec
uint32 nanosec
