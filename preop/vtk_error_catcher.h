#pragma once
// Internal to preop/: collects the errors a VTK algorithm reports (instead of VTK printing them
// to the terminal and carrying on), so the caller can throw with the reason.

#include <vtkCommand.h>
#include <vtkObject.h>
#include <vtkSmartPointer.h>

#include <string>

namespace ostnav::preop {

class VtkErrorCatcher : public vtkCommand {
 public:
  static VtkErrorCatcher* New() { return new VtkErrorCatcher; }

  // Watches `object` for errors and warnings (warnings are kept apart: not fatal).
  static vtkSmartPointer<VtkErrorCatcher> Watch(vtkObject* object) {
    vtkSmartPointer<VtkErrorCatcher> catcher = vtkSmartPointer<VtkErrorCatcher>::New();
    object->AddObserver(vtkCommand::ErrorEvent, catcher);
    object->AddObserver(vtkCommand::WarningEvent, catcher);
    return catcher;
  }

  void Execute(vtkObject*, unsigned long event, void* call_data) override {
    const char* text = static_cast<const char*>(call_data);
    std::string& into = event == vtkCommand::ErrorEvent ? errors_ : warnings_;
    if (!into.empty()) into += "; ";
    into += text == nullptr ? "(no message)" : Trim(text);
  }

  bool HasErrors() const { return !errors_.empty(); }
  const std::string& errors() const { return errors_; }

 private:
  // VTK messages start with "ERROR: In file, line N\nvtkClass (0x...): reason": keep the reason.
  static std::string Trim(std::string text) {
    const std::size_t colon = text.find("): ");
    if (colon != std::string::npos) text = text.substr(colon + 3);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    return text;
  }
  std::string errors_;
  std::string warnings_;
};

}  // namespace ostnav::preop
