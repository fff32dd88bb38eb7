sensor_height: 2.1  # "about 2.1 m" (SOURCE.txt)
