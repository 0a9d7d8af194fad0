"""The design step: gains from the vehicle (placeholder until i18-design's package lands)."""
