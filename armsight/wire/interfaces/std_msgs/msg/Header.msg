# When (acquisition time) and in which coordinate frame the data of a message holds.
builtin_interfaces/Time stamp
string frame_id
