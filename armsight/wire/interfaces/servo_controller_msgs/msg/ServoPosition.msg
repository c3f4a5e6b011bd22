uint16 id
float32 position
