// SPDX-License-Identifier: BSD-3-Clause
// Counts (and keeps the last of) the ErrorEvents an object raises, so tests can require a
// vtkErrorMacro on bad input without it reaching the terminal.
#pragma once

#include "vtkCommand.h"

#include <string>

class ErrorObserver : public vtkCommand
{
public:
  static ErrorObserver* New() { return new ErrorObserver; }
  void Execute(vtkObject*, unsigned long event, void* data) override
  {
    if (event != vtkCommand::ErrorEvent)
      return;
    ++this->Count;
    // Keep the message, not the file/line/object preamble of vtkErrorMacro.
    std::string m = data ? static_cast<const char*>(data) : "";
    const size_t p = m.find("): ");
    this->Last = p == std::string::npos ? m : m.substr(p + 3);
    while (!this->Last.empty() && (this->Last.back() == '\n' || this->Last.back() == ' '))
      this->Last.pop_back();
  }
  void Reset()
  {
    this->Count = 0;
    this->Last.clear();
  }
  int Count = 0;
  std::string Last;
};
