sensor_height: 2.1  # "about 2.1 m" (SOURCE.txt); the road in the scan sits 1.97-2.1 m below
