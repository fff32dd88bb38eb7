"""The long-lived training run on drawn worlds (`cad-train run`)."""
