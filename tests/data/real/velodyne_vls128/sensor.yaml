sensor_height: 2.0  # "about 2.0 m" (SOURCE.txt)
